//! Law: contact bond between two disks (PFC contact-bond model).
//!
//! Normal force F_n = k_n (L₀ − d) with L₀ the centre distance when the bond
//! was made — positive in compression, negative (tension) allowed; shear
//! force incremental, F_s ← F_s + k_s v_t Δt, with no Coulomb cap. The bond
//! breaks when the tension −F_n reaches the tensile strength or |F_s| the
//! shear strength; the pair then falls back to the ordinary contact law.

use crate::model::{Bond, BondFailure};

/// New (normal, shear) force of an intact bond at centre distance `d`, or
/// the failure mode if the new forces exceed a strength.
#[inline]
pub fn bond_forces(b: &Bond, d: f64, vt: f64, dt: f64) -> Result<(f64, f64), BondFailure> {
    let fn_ = b.kn * (b.rest_length - d);
    let fs = b.fs + b.ks * vt * dt;
    if -fn_ >= b.tensile_strength {
        Err(BondFailure::Tension)
    } else if fs.abs() >= b.shear_strength {
        Err(BondFailure::Shear)
    } else {
        Ok((fn_, fs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bond() -> Bond {
        Bond {
            i: 0,
            j: 1,
            kn: 10.0,
            ks: 5.0,
            tensile_strength: 1.0,
            shear_strength: 2.0,
            fs: 0.0,
            fn_: 0.0,
            rest_length: 1.0,
        }
    }

    #[test]
    fn carries_tension_below_strength_and_breaks_at_it() {
        let b = bond();
        let (fn_, fs) = bond_forces(&b, 1.05, 0.0, 1.0).unwrap();
        assert!(
            (fn_ + 0.5).abs() < 1e-12 && fs == 0.0,
            "tension −0.5, got {fn_}"
        );
        assert_eq!(bond_forces(&b, 1.1, 0.0, 1.0), Err(BondFailure::Tension));
        let (fn_, _) = bond_forces(&b, 0.9, 0.0, 1.0).unwrap();
        assert!((fn_ - 1.0).abs() < 1e-12, "compression 1.0, got {fn_}");
    }

    #[test]
    fn breaks_in_shear_at_shear_strength() {
        let b = bond();
        assert!(bond_forces(&b, 1.0, 0.39, 1.0).is_ok());
        assert_eq!(bond_forces(&b, 1.0, 0.4, 1.0), Err(BondFailure::Shear));
    }
}
