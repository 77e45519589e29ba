//! The fixes of a scene (LAMMPS fixes, YADE engines): the processes that act
//! on it every step besides the pair laws — agitation, servo walls,
//! growth, buoyancy, and whatever a later process brings (decay). They are an ordered
//! list in the scene, so they persist from stage to stage and a checkpoint
//! says itself what acts on its particles. The engine runs each fix in the
//! loop's fixed slots, in list order (`engine::fixes`).
//!
//! On disk every fix is a tagged, versioned entry — its tag, the version of
//! its payload and the payload's own bincode — so adding a fix needs no
//! checkpoint format bump, and a checkpoint holding a fix this build does
//! not know (a newer build's) is refused with a message naming the tag.
//!
//! Adding a fix: its payload type (serde), one line in the `fixes!` table
//! below, and its slots in one engine file (`engine::fixes`).

use super::{Agitation, KindId, Servo};
use serde::{Deserialize, Serialize};

/// The servo of one wall (index into `WallSet::walls`): each step, before
/// motion, the wall's speed is set from the stress it measures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallServo {
    pub wall: u32,
    pub servo: Servo,
}

/// Growth of the disks of one kind (thesis p2 §2.5, `engine::growth`):
/// before forces, every free disk of `kind` expands by its own growth-rate
/// factor times the smallest of the common interface speed, its energy
/// limit Δr_E and its motion limit Δr_t.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GrowthFix {
    pub kind: KindId,
    /// Area rate per box area (the rate in m²/s is this × the box area at
    /// each step), 1/s.
    pub area_rate: f64,
    /// Energy fraction of eq. 15.
    pub fract: f64,
    /// γ · correction of the kind's Mie law, J/m².
    pub gamma_eff: f64,
    /// Relative spread w of the disks' growth-rate factors f ∈ [1 − w, 1].
    pub rate_dispersion: f64,
    /// Seed of the factors (a hash of seed and disk id).
    pub seed: u64,
}

/// Splitting into three (thesis p2 §2.5, `engine::splitting`): at the end
/// of a step every free disk of `kind` past its maximum radius (the
/// smallest grain near it / `split_ratio`, or `max_radius`) splits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SplitFix {
    pub kind: KindId,
    pub split_ratio: f64,
    /// A fixed maximum radius, m, instead of the grain rule.
    pub max_radius: Option<f64>,
    /// Seed of the children's orientation draws (keyed by step and id).
    pub seed: u64,
}

/// Periodic boundary along x (LAMMPS `boundary p f`): the strip
/// [lo, lo + length) repeats itself, so a disk leaving one side enters the
/// other and disks near the two sides interact through the boundary (the
/// nearest image). The box's left and right walls are not walls while it
/// holds. Supported for scenes of one surface-tensed kind (the Mie pass
/// sees the images; the granular contact pass does not), checked at every
/// stage boundary (`Scene::check_interactions`). It is a fix because it
/// acts every step (after motion it maps positions back into the strip).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodicX {
    /// Left end of the strip, m.
    pub lo: f64,
    /// Period, m.
    pub length: f64,
}

impl PeriodicX {
    /// `x` mapped into [lo, lo + length).
    #[inline]
    pub fn wrap(&self, x: f64) -> f64 {
        let w = self.lo + (x - self.lo).rem_euclid(self.length);
        // rem_euclid may round up to exactly `length`.
        if w >= self.lo + self.length {
            self.lo
        } else {
            w
        }
    }

    /// The nearest-image form of a separation `dx` of two wrapped points
    /// (|dx| < length): dx − length · round(dx / length), ties to even —
    /// the same operations the Mie kernels perform, so every path agrees
    /// bit for bit.
    #[inline]
    pub fn nearest(&self, dx: f64) -> f64 {
        dx - self.length * (dx * (1.0 / self.length)).round_ties_even()
    }
}

/// Canonical stochastic velocity rescaling (Bussi, Donadio & Parrinello,
/// J. Chem. Phys. 126, 014101, 2007; LAMMPS `fix temp/csvr`) of one kind's
/// free disks, a thermostat that keeps the fluid's flow: each step after
/// motion, the disks' velocities about their common mean velocity are
/// scaled by one factor, drawn so that their kinetic energy relaxes to the
/// target over `relaxation_steps` with the canonical fluctuations.
/// Momentum is kept, and a velocity field is scaled as a whole — where the
/// agitation's kicks (lab-frame velocity resets) and local damping
/// (−α |F| sign v) act on every disk's own velocity and so brake any
/// collective flow (`engine::stochastic_rescale`). Its disks have no local
/// damping. A cold kind (kinetic energy below 1e-6 of the target) is first
/// given velocities of random direction and the target energy, as one
/// round of kicks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StochasticRescale {
    pub kind: KindId,
    /// Target mean kinetic energy per disk about the mean velocity, J/m
    /// (k_B T of the 2D ensemble; the agitation's `target_energy`).
    pub target_energy: f64,
    /// Relaxation time τ of the kinetic energy, steps (≥ 1).
    pub relaxation_steps: f64,
    /// Seed of the draws (one stream per step).
    pub seed: u64,
}

/// Buoyancy and drag of one kind's disks in a still fluid (seawater
/// around methane bubbles or settling grains; `engine::buoyancy`): each
/// disk feels Archimedes' force ρ_f g A upward (A = πr², per metre of
/// depth; the scene's `gravity` supplies the weight) and a linear drag
/// −c v, with c = 9πμ/2 per metre of depth — the one coefficient with
/// which a disk of any radius reaches the Stokes speed of the rigid sphere
/// of its radius, v = 2 Δρ g r² / (9μ). Micro-bubbles in seawater carry
/// surfactants and rise as rigid spheres, not at the 1.5× faster
/// Hadamard–Rybczynski speed of a clean bubble (Clift, Grace & Weber 1978,
/// "Bubbles, Drops, and Particles", ch. 3). The drag replaces the kind's
/// local damping (0 while the fix holds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Buoyancy {
    pub kind: KindId,
    /// Density of the surrounding fluid, kg/m³.
    pub fluid_density: f64,
    /// Dynamic viscosity of the fluid, Pa s.
    pub viscosity: f64,
}

/// A fix as it is stored: tag, payload version, payload bytes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FixEntry {
    pub tag: String,
    pub version: u32,
    pub payload: Vec<u8>,
}

fn encode<T: Serialize>(v: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(v, bincode::config::standard()).expect("fix payload encodes")
}

fn decode<T: for<'de> Deserialize<'de>>(tag: &str, bytes: &[u8]) -> Result<T, String> {
    match bincode::serde::decode_from_slice::<T, _>(bytes, bincode::config::standard()) {
        Ok((v, used)) if used == bytes.len() => Ok(v),
        Ok((_, used)) => Err(format!(
            "fix `{tag}`: {} trailing payload bytes",
            bytes.len() - used
        )),
        Err(e) => Err(format!("fix `{tag}`: payload does not decode: {e}")),
    }
}

macro_rules! fixes {
    ($($variant:ident($ty:ty) = $tag:literal, version $version:literal;)*) => {
        /// One fix of the scene.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(into = "FixEntry", try_from = "FixEntry")]
        pub enum Fix {
            $($variant($ty)),*
        }

        /// The fix tags this build knows, with their payload versions.
        pub const FIX_TAGS: &[(&str, u32)] = &[$(($tag, $version)),*];

        impl Fix {
            pub fn tag(&self) -> &'static str {
                match self {
                    $(Fix::$variant(_) => $tag),*
                }
            }
        }

        impl From<Fix> for FixEntry {
            fn from(f: Fix) -> FixEntry {
                match &f {
                    $(Fix::$variant(v) => FixEntry {
                        tag: $tag.to_string(),
                        version: $version,
                        payload: encode(v),
                    }),*
                }
            }
        }

        impl TryFrom<FixEntry> for Fix {
            type Error = String;
            fn try_from(e: FixEntry) -> Result<Fix, String> {
                match e.tag.as_str() {
                    $($tag => {
                        if e.version != $version {
                            return Err(format!(
                                "fix `{}` has payload version {}, this build reads version {}",
                                e.tag, e.version, $version
                            ));
                        }
                        decode::<$ty>($tag, &e.payload).map(Fix::$variant)
                    })*
                    other => Err(format!(
                        "the checkpoint holds the fix `{other}` (version {}), which this build does not know (known: {})",
                        e.version,
                        FIX_TAGS.iter().map(|(t, _)| *t).collect::<Vec<_>>().join(", ")
                    )),
                }
            }
        }
    };
}

fixes! {
    Agitation(Agitation) = "agitation", version 1;
    Servo(WallServo) = "servo", version 1;
    Growth(GrowthFix) = "growth", version 2;
    Split(SplitFix) = "split", version 1;
    Periodic(PeriodicX) = "periodic_x", version 1;
    Rescale(StochasticRescale) = "stochastic_rescale", version 1;
    Buoyancy(Buoyancy) = "buoyancy", version 1;
}

impl Fix {
    /// The kind the fix acts on, if it acts on one kind.
    pub fn kind_mut(&mut self) -> Option<&mut KindId> {
        match self {
            Fix::Agitation(a) => Some(&mut a.kind),
            Fix::Servo(_) => None,
            Fix::Growth(g) => Some(&mut g.kind),
            Fix::Split(s) => Some(&mut s.kind),
            Fix::Periodic(_) => None,
            Fix::Rescale(r) => Some(&mut r.kind),
            Fix::Buoyancy(b) => Some(&mut b.kind),
        }
    }

    /// One line for `inspect`: the fix and its parameters.
    pub fn describe(&self, scene: &super::Scene) -> String {
        let walls = &scene.walls;
        match self {
            Fix::Agitation(a) => format!(
                "agitation of {} ({:.3e} J/m, kick probability {}, damping {})",
                scene.kind_name(a.kind),
                a.target_energy,
                a.kick_probability,
                a.damping
            ),
            Fix::Servo(s) => format!(
                "servo on the {} wall ({:.4e} Pa, gain {}, ≤ {:.3e} m/s)",
                walls
                    .walls
                    .get(s.wall as usize)
                    .map_or("missing", |w| w.name.as_str()),
                s.servo.target_stress,
                s.servo.gain,
                s.servo.max_speed
            ),
            Fix::Growth(g) => format!(
                "growth of {} ({:.3e} box areas/s, fract {})",
                scene.kind_name(g.kind),
                g.area_rate,
                g.fract
            ),
            Fix::Split(s) => format!(
                "splitting of {} (max radius {})",
                scene.kind_name(s.kind),
                s.max_radius
                    .map_or(format!("smallest grain / {}", s.split_ratio), |r| {
                        format!("{r:.3e} m")
                    })
            ),
            Fix::Periodic(p) => format!(
                "periodic along x over [{:.4e}, {:.4e}) m",
                p.lo,
                p.lo + p.length
            ),
            Fix::Rescale(r) => format!(
                "stochastic velocity rescaling of {} ({:.3e} J/m, τ = {} steps)",
                scene.kind_name(r.kind),
                r.target_energy,
                r.relaxation_steps
            ),
            Fix::Buoyancy(b) => format!(
                "buoyancy and Stokes drag of {} in a fluid of {} kg/m³, {:.3e} Pa s",
                scene.kind_name(b.kind),
                b.fluid_density,
                b.viscosity
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::KindId;

    fn roundtrip(f: &Fix) -> Result<Fix, String> {
        let bytes = encode(f);
        bincode::serde::decode_from_slice::<Fix, _>(&bytes, bincode::config::standard())
            .map(|(f, _)| f)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn fixes_round_trip_and_unknown_tags_are_named() {
        let ag = Fix::Agitation(Agitation {
            kind: KindId(1),
            target_energy: 1e-12,
            kick_probability: 0.1,
            damping: 0.02,
            seed: 7,
        });
        let sv = Fix::Servo(WallServo {
            wall: 3,
            servo: Servo {
                target_stress: 1e5,
                gain: 0.5,
                max_speed: 0.1,
            },
        });
        assert_eq!(roundtrip(&ag).unwrap(), ag);
        assert_eq!(roundtrip(&sv).unwrap(), sv);
        let future = FixEntry {
            tag: "decay".into(),
            version: 1,
            payload: vec![1, 2, 3],
        };
        let e = Fix::try_from(future.clone()).unwrap_err();
        assert!(
            e.contains("`decay`") && e.contains("agitation, servo, growth, split, periodic_x"),
            "{e}"
        );
        // Through the decoder, as a checkpoint would meet it.
        let bytes = encode(&future);
        let e = bincode::serde::decode_from_slice::<Fix, _>(&bytes, bincode::config::standard())
            .unwrap_err()
            .to_string();
        assert!(e.contains("`decay`"), "{e}");
        let newer = FixEntry {
            version: 2,
            ..FixEntry::from(sv)
        };
        assert!(Fix::try_from(newer).unwrap_err().contains("version 2"));
    }
}
