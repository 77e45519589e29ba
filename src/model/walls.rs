//! Rigid, axis-aligned walls of the sample box; a servo is a fix of the
//! scene (`model::fixes::WallServo`), not a property of the wall.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    X,
    Y,
}

/// Which side of the box a wall closes: `Low` faces +axis, `High` faces −axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    Low,
    High,
}

/// PFC-style servo: each step the wall moves inward at
/// v = clamp(G (σ_target − σ_measured), ±v_max), G = α L / (Σk_contacts Δt).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Servo {
    /// Target normal stress on the wall, Pa (compression positive).
    pub target_stress: f64,
    /// Relaxation factor α of the adaptive gain (0 < α ≤ 1).
    pub gain: f64,
    /// Speed cap, m/s.
    pub max_speed: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub name: String,
    pub axis: Axis,
    pub side: Side,
    /// Coordinate of the wall line along `axis`, m.
    pub position: f64,
    /// Velocity along `axis` (not along the normal), m/s.
    pub velocity: f64,
    /// Wall normal stiffness, N/m (in series with the particle's).
    pub kn: f64,
    pub ks: f64,
    pub friction: f64,
    /// Where along the wall line it exists: [lo, hi] of the other
    /// coordinate (`None` = the whole line). The shear box's halves use it.
    pub extent: Option<[f64; 2]>,
    /// Velocity along the wall line, m/s (a rough platen dragging the
    /// sample); enters the contact kinematics only.
    pub tangential_velocity: f64,
}

impl Wall {
    /// Unit inward normal component along the wall's axis (+1 or −1).
    pub fn inward(&self) -> f64 {
        match self.side {
            Side::Low => 1.0,
            Side::High => -1.0,
        }
    }

    /// Whether a point with coordinate `along` (on the other axis) faces the wall.
    pub fn covers(&self, along: f64) -> bool {
        self.extent
            .is_none_or(|[lo, hi]| along >= lo && along <= hi)
    }
}

/// The four walls of a rectangular box, in the fixed order left, right,
/// bottom, top.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallSet {
    pub walls: Vec<Wall>,
}

pub const LEFT: usize = 0;
pub const RIGHT: usize = 1;
pub const BOTTOM: usize = 2;
pub const TOP: usize = 3;

impl WallSet {
    /// A box [0, width] × [0, height] with all walls fixed.
    pub fn rectangle(width: f64, height: f64, kn: f64, ks: f64, friction: f64) -> Self {
        let w = |name: &str, axis, side, position| Wall {
            name: name.to_string(),
            axis,
            side,
            position,
            velocity: 0.0,
            kn,
            ks,
            friction,
            extent: None,
            tangential_velocity: 0.0,
        };
        WallSet {
            walls: vec![
                w("left", Axis::X, Side::Low, 0.0),
                w("right", Axis::X, Side::High, width),
                w("bottom", Axis::Y, Side::Low, 0.0),
                w("top", Axis::Y, Side::High, height),
            ],
        }
    }

    pub fn width(&self) -> f64 {
        self.walls[RIGHT].position - self.walls[LEFT].position
    }

    pub fn height(&self) -> f64 {
        self.walls[TOP].position - self.walls[BOTTOM].position
    }

    /// Length of a wall (the box extent along the other axis, cut to the
    /// wall's own extent), m.
    pub fn length(&self, w: usize) -> f64 {
        let (lo, hi) = match self.walls[w].axis {
            Axis::X => (self.walls[BOTTOM].position, self.walls[TOP].position),
            Axis::Y => (self.walls[LEFT].position, self.walls[RIGHT].position),
        };
        match self.walls[w].extent {
            Some([a, b]) => (hi.min(b) - lo.max(a)).max(0.0),
            None => hi - lo,
        }
    }
}
