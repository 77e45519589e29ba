//! Head-on collision of two equal disks against the analytic linear-spring
//! solution.
//!
//! Undamped: the overlap δ obeys m_eff δ̈ = −k δ with m_eff = m/2 and k the
//! series stiffness, so contact lasts half a period, t_c = π √(m_eff/k), and
//! the disks leave with their approach speed (e = 1).
//!
//! With PFC local damping (force −α|F| sign(v) on each disk): while the
//! contact loads, each disk's velocity opposes its contact force, so the
//! damping force adds to it: m_eff δ̈ = −(1+α) k δ. The approach speed v₀
//! reaches the maximum overlap δ_m = v₀/ω₁, ω₁ = √((1+α)k/m_eff). While it
//! unloads, velocity and force agree and the damping subtracts:
//! m_eff δ̈ = −(1−α) k δ, released from rest at δ_m the exit speed is
//! v₁ = δ_m ω₂, ω₂ = √((1−α)k/m_eff). Hence
//!   e = v₁/v₀ = ω₂/ω₁ = √((1−α)/(1+α)),
//!   t_c = (π/2)(1/ω₁ + 1/ω₂).

use clathrate::engine::{step, Workspace};
use clathrate::model::{
    ContactStore, InteractionTable, Kind, KindId, Material, Particles, RngState, Role, Scene,
    Settings, WallSet,
};
use nalgebra::Vector2;
use std::f64::consts::PI;

const R: f64 = 1e-3;
const KN: f64 = 1e6;
const RHO: f64 = 2650.0;
const V0: f64 = 0.01;

fn scene(alpha: f64) -> Scene {
    let mut p = Particles::default();
    let gap = 0.2 * R;
    p.push(
        0,
        Vector2::new(0.5 - R - gap, 0.5),
        Vector2::new(V0 / 2.0, 0.0),
        0.0,
        R,
        RHO,
        KindId(0),
    );
    p.push(
        1,
        Vector2::new(0.5 + R + gap, 0.5),
        Vector2::new(-V0 / 2.0, 0.0),
        0.0,
        R,
        RHO,
        KindId(0),
    );
    let kinds = vec![Kind::of_role(
        Role::Sediment,
        Material {
            kn: KN,
            ks: KN,
            friction: 0.0,
            density: RHO,
        },
    )];
    Scene {
        particles: p,
        interactions: InteractionTable::linear_between(&kinds),
        kinds,
        walls: WallSet::rectangle(1.0, 1.0, KN, 0.0, 0.0),
        contacts: ContactStore::default(),
        settings: Settings {
            damping: alpha,
            ..Settings::default()
        },
        time: 0.0,
        step: 0,
        rng: RngState::from_seed_u64(0),
        fixes: Vec::new(),
        clumps: Vec::new(),
        bonds: Vec::new(),
        next_id: 2,
    }
}

/// (contact duration, restitution coefficient) measured with time step dt.
fn collide(alpha: f64, dt: f64) -> (f64, f64) {
    let mut s = scene(alpha);
    let mut ws = Workspace::default();
    let mut in_contact = 0u64;
    let mut touched = false;
    for _ in 0..1_000_000 {
        let st = step(&mut s, &mut ws, dt).expect("stable");
        if st.pair_contacts > 0 {
            in_contact += 1;
            touched = true;
        } else if touched {
            break;
        }
    }
    assert!(touched, "disks never met");
    let v_rel = s.particles.vel[1].x - s.particles.vel[0].x;
    (in_contact as f64 * dt, v_rel / V0)
}

fn masses() -> (f64, f64) {
    let m = RHO * PI * R * R;
    (m / 2.0, KN / 2.0) // m_eff, series stiffness
}

#[test]
fn undamped_contact_lasts_half_a_period_and_is_elastic() {
    let (m_eff, k) = masses();
    let t_c = PI * (m_eff / k).sqrt();
    let dt = t_c / 1000.0;
    let (t, e) = collide(0.0, dt);
    assert!(
        ((t - t_c) / t_c).abs() < 0.01,
        "duration {t} vs analytic {t_c}"
    );
    assert!((e - 1.0).abs() < 0.01, "restitution {e} vs 1");
}

#[test]
fn local_damping_gives_closed_form_restitution_and_duration() {
    let (m_eff, k) = masses();
    for alpha in [0.1, 0.3, 0.7] {
        let w1 = ((1.0 + alpha) * k / m_eff).sqrt();
        let w2 = ((1.0 - alpha) * k / m_eff).sqrt();
        let t_c = 0.5 * PI * (1.0 / w1 + 1.0 / w2);
        let e_c = ((1.0 - alpha) / (1.0 + alpha)).sqrt();
        let (t, e) = collide(alpha, t_c / 2000.0);
        assert!(
            ((e - e_c) / e_c).abs() < 0.01,
            "α = {alpha}: e = {e}, closed form {e_c}"
        );
        assert!(
            ((t - t_c) / t_c).abs() < 0.01,
            "α = {alpha}: t = {t}, closed form {t_c}"
        );
    }
}

#[test]
fn result_converges_with_the_time_step() {
    // First-order error in the contact onset: halving dt must not increase it.
    let (m_eff, k) = masses();
    let t_c = PI * (m_eff / k).sqrt();
    let err = |n: f64| ((collide(0.0, t_c / n).0 - t_c) / t_c).abs();
    assert!(err(400.0) <= err(100.0) + 1e-12);
}
