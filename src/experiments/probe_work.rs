//! Slots of a probe driven at a constant step along one axis through an
//! ensemble (the shells and random-ensemble experiments): the work done
//! against the force on it, summed at the end of each step.

use crate::engine::stepping::{Flow, Hooks};
use crate::engine::{StepStats, Workspace};
use crate::model::Scene;
use anyhow::Result;

/// Where the probe was (before the step) and the work so far (after it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    pub position: f64,
    pub work: f64,
}

pub struct ProbeWork {
    probe: usize,
    /// 0 = x, 1 = y.
    axis: usize,
    /// Drive per step, m.
    dx: f64,
    /// Work against the attraction only (needs the Mie pass's `record`)
    /// rather than against the whole force.
    attraction_only: bool,
    /// Work so far, J/m.
    pub work: f64,
    /// Per step, when asked for.
    pub trace: Option<Vec<TracePoint>>,
    position: f64,
}

impl ProbeWork {
    pub fn new(probe: usize, axis: usize, dx: f64, attraction_only: bool, trace: bool) -> Self {
        ProbeWork {
            probe,
            axis,
            dx,
            attraction_only,
            work: 0.0,
            trace: trace.then(Vec::new),
            position: 0.0,
        }
    }
}

impl Hooks for ProbeWork {
    fn before_forces(&mut self, scene: &mut Scene, _k: u64, _dt: f64) -> Result<()> {
        self.position = scene.particles.pos[self.probe][self.axis];
        Ok(())
    }

    fn end_of_step(
        &mut self,
        _scene: &mut Scene,
        ws: &Workspace,
        _stats: &StepStats,
        _k: u64,
        _dt: f64,
    ) -> Result<Flow> {
        let f = if self.attraction_only {
            ws.mie.attraction[self.probe]
        } else {
            ws.force(self.probe)
        };
        self.work -= f[self.axis] * self.dx;
        if let Some(t) = &mut self.trace {
            t.push(TracePoint {
                position: self.position,
                work: self.work,
            });
        }
        Ok(Flow::Continue)
    }
}
