//! The one stepping loop: its slots run in their fixed order, output comes
//! every N steps, at the stop and at the last step, a safe point follows
//! every output the loop goes on from (and `run_from` continues there
//! exactly), and the after-forces slot acts as a body force.

use anyhow::Result;
use clathrate::engine::stepping::{self, Flow, Hooks, TimeStep};
use clathrate::engine::{StepStats, Workspace};
use clathrate::model::topology::NewParticle;
use clathrate::model::{Kind, Material, PairLaw, Role, Scene};
use nalgebra::Vector2;

/// A free disk (r = 1 mm, 1000 kg/m³) in the middle of a 1 m empty box,
/// no damping.
fn one_disk() -> Scene {
    let mut s = clathrate::stages::grow::empty_box(1.0);
    s.settings.damping = 0.0;
    let kind = s
        .add_kind(Kind::of_role(
            Role::Sediment,
            Material {
                kn: 1e6,
                ks: 1e6,
                friction: 0.0,
                density: 1000.0,
            },
        ))
        .unwrap();
    // A new kind has no laws: a disk of a kind without one is refused.
    let law = PairLaw::linear_between(&s.kinds[0], &s.kinds[0]);
    s.set_law(kind, kind, law).unwrap();
    s.insert_particle(NewParticle {
        pos: Vector2::new(0.5, 0.5),
        vel: Vector2::zeros(),
        omega: 0.0,
        radius: 1e-3,
        density: 1000.0,
        kind,
    })
    .unwrap();
    s
}

#[derive(Default)]
struct Log {
    calls: Vec<String>,
    stop_at: Option<u64>,
    body_force: Vector2<f64>,
}

impl Hooks for Log {
    fn before_forces(&mut self, _s: &mut Scene, k: u64, _dt: f64) -> Result<()> {
        self.calls.push(format!("before {k}"));
        Ok(())
    }
    fn after_forces(&mut self, _s: &Scene, force: &mut [Vector2<f64>]) {
        self.calls.push("after".into());
        force[0] += self.body_force;
    }
    fn end_of_step(
        &mut self,
        _s: &mut Scene,
        _ws: &Workspace,
        _st: &StepStats,
        k: u64,
        _dt: f64,
    ) -> Result<Flow> {
        self.calls.push(format!("end {k}"));
        Ok(if self.stop_at == Some(k) {
            Flow::Stop
        } else {
            Flow::Continue
        })
    }
    fn output(&mut self, _s: &Scene, _st: &StepStats, k: u64, _dt: f64) -> Result<()> {
        self.calls.push(format!("output {k}"));
        Ok(())
    }
    fn safe_point(&mut self, _s: &Scene, k: u64) -> Result<()> {
        self.calls.push(format!("safe {k}"));
        Ok(())
    }
}

#[test]
fn slots_run_in_order_and_output_every_n_steps_and_at_the_last() {
    let mut s = one_disk();
    let mut log = Log::default();
    let (steps, stopped) = stepping::run(
        &mut s,
        &mut Workspace::default(),
        &mut log,
        TimeStep::Fixed(1e-6),
        3,
        2,
    )
    .unwrap();
    assert_eq!((steps, stopped), (3, false));
    // A safe point follows an output the loop goes on from (not the last).
    let want = [
        "before 1", "after", "end 1", "before 2", "after", "end 2", "output 2", "safe 2",
        "before 3", "after", "end 3", "output 3",
    ];
    assert_eq!(log.calls, want);
}

#[test]
fn a_stop_outputs_and_ends_the_loop() {
    let mut s = one_disk();
    let mut log = Log {
        stop_at: Some(2),
        ..Log::default()
    };
    let r = stepping::run(
        &mut s,
        &mut Workspace::default(),
        &mut log,
        TimeStep::FromState,
        100,
        50,
    )
    .unwrap();
    assert_eq!(r, (2, true));
    assert_eq!(log.calls.last().unwrap(), "output 2");
    assert_eq!(s.step, 2);
}

#[test]
fn the_after_forces_slot_is_a_body_force() {
    // F = 1 N/m on a disk of mass ρπr² = 3.14e-3 kg/m: after n steps of
    // dt, v = n F dt / m (symplectic Euler, no damping), to rounding.
    let mut s = one_disk();
    let m = 1000.0 * std::f64::consts::PI * 1e-6;
    let dt = 1e-5;
    let mut log = Log {
        body_force: Vector2::new(0.0, 1.0),
        ..Log::default()
    };
    stepping::run(
        &mut s,
        &mut Workspace::default(),
        &mut log,
        TimeStep::Fixed(dt),
        100,
        u64::MAX,
    )
    .unwrap();
    let v = s.particles.vel[0];
    let want = 100.0 * dt / m;
    assert!((v.y - want).abs() <= 1e-12 * want, "v = {v:?}, want {want}");
    assert_eq!(v.x, 0.0);
}

#[test]
fn a_stop_has_no_safe_point_after_its_output() {
    let mut s = one_disk();
    let mut log = Log {
        stop_at: Some(4),
        ..Log::default()
    };
    stepping::run(
        &mut s,
        &mut Workspace::default(),
        &mut log,
        TimeStep::FromState,
        10,
        2,
    )
    .unwrap();
    let tail: Vec<&str> = log.calls.iter().rev().take(3).map(String::as_str).collect();
    assert_eq!(tail, ["output 4", "end 4", "after"]);
    assert!(log.calls.contains(&"safe 2".to_string()));
}

#[test]
fn run_from_a_safe_point_continues_as_the_uninterrupted_loop() {
    // The whole run against one cut after its safe point at step 4 and
    // continued with `run_from` on a fresh workspace: the same slots from
    // step 5 on, the same state bit for bit.
    let force = Vector2::new(0.3, 1.0);
    let mut whole = one_disk();
    let mut log_w = Log {
        body_force: force,
        ..Log::default()
    };
    let dt = TimeStep::Fixed(1e-5);
    let r = stepping::run(&mut whole, &mut Workspace::default(), &mut log_w, dt, 9, 2).unwrap();
    assert_eq!(r, (9, false));

    let mut cut = one_disk();
    let mut log_a = Log {
        body_force: force,
        ..Log::default()
    };
    // The first four steps, as the whole run took them (its output and
    // safe point at 4 change no state).
    for k in 1..=4 {
        stepping::step_once(&mut cut, &mut Workspace::default(), &mut log_a, dt, k).unwrap();
    }
    let mut log_b = Log {
        body_force: force,
        ..Log::default()
    };
    let r =
        stepping::run_from(4, &mut cut, &mut Workspace::default(), &mut log_b, dt, 9, 2).unwrap();
    assert_eq!(r, (9, false));
    let after_safe_4 = log_w.calls.iter().position(|c| c == "safe 4").unwrap() + 1;
    assert_eq!(log_b.calls, log_w.calls[after_safe_4..]);
    assert_eq!(cut.step, whole.step);
    assert_eq!(
        (
            cut.particles.pos[0].x.to_bits(),
            cut.particles.vel[0].y.to_bits()
        ),
        (
            whole.particles.pos[0].x.to_bits(),
            whole.particles.vel[0].y.to_bits()
        )
    );
}
