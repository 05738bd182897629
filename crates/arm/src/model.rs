//! Link parameters and the [`Arm`] they build.

use crate::MAX_LINKS;

/// The ellipse that encloses a link, in the link's frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Ellipse {
    /// Distance from the link's joint to the ellipse centre, along the link (m).
    pub center: f64,
    /// Semi-axis along the link (m).
    pub a: f64,
    /// Semi-axis across the link (m).
    pub b: f64,
}

/// A closed interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Lower end (may be −∞).
    pub lo: f64,
    /// Upper end (may be +∞).
    pub hi: f64,
}

impl Limits {
    /// The interval [lo, hi].
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }
    /// No limit: (−∞, +∞).
    pub const UNBOUNDED: Limits = Limits { lo: f64::NEG_INFINITY, hi: f64::INFINITY };
    /// Whether `x` lies in the interval (within `tol`).
    pub fn contains(&self, x: f64, tol: f64) -> bool {
        x >= self.lo - tol && x <= self.hi + tol
    }
    /// `x` clamped into the interval.
    pub fn clamp(&self, x: f64) -> f64 {
        x.max(self.lo).min(self.hi)
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::UNBOUNDED
    }
}

/// Physical parameters of one link.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Link {
    /// Joint to next joint (m).
    pub length: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Rotational inertia about the centre of mass (kg m²).
    pub inertia: f64,
    /// Joint to centre of mass along the link (m).
    pub com: f64,
    /// The enclosing ellipse.
    pub ellipse: Ellipse,
    /// Joint angle limits (rad).
    pub q: Limits,
    /// Joint velocity limits (rad/s).
    pub qd: Limits,
    /// Joint torque limits (N m).
    pub tau: Limits,
}

/// Why an arm could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ArmError {
    /// Too few or too many links.
    #[error("an arm needs between 1 and {max} links, got {got}")]
    LinkCount {
        /// Links given.
        got: usize,
        /// The most an arm may have ([`crate::MAX_LINKS`]).
        max: usize,
    },
    /// A link parameter out of its range.
    #[error("link {link}: `{key}` must be {expected}, got {value}")]
    BadParameter {
        /// 0-based index of the link.
        link: usize,
        /// The parameter's name.
        key: &'static str,
        /// What it must be, in words.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// Gravity is not a finite number (the payload: the value given).
    #[error("gravity must be a finite number, got {0}")]
    BadGravity(f64),
}

/// A planar serial chain of revolute links. Joint 1 sits at the base origin;
/// link angle φ_L = q_1 + … + q_L is measured from the base x axis; gravity
/// (if any) points along −y.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    n: usize,
    links: [Link; MAX_LINKS],
    gravity: f64,
}

impl Arm {
    /// The thesis's 2-link arm (Table 4.1), exactly as
    /// `data/arms/two-link.toml` (a scenario test checks the two agree), with
    /// the gravity given: the one in-code fixture for tests and benchmarks
    /// that must not depend on file loading.
    pub fn thesis_two_link(gravity: f64) -> Arm {
        let link = |length, mass, inertia, com, center, a, b, tau: f64| Link {
            length,
            mass,
            inertia,
            com,
            ellipse: Ellipse { center, a, b },
            q: Limits::new(-3.1416, 3.1416),
            qd: Limits::new(-10.0, 10.0),
            tau: Limits::new(-tau, tau),
        };
        Arm::new(
            &[
                link(0.32, 9.244, 0.2097, 0.16, 0.16, 0.2568209493012593, 0.09414403857918992, 30.0),
                link(0.21, 3.529, 0.0206, 0.046, 0.083545, 0.1736519507520719, 0.0641708656634769, 6.0),
            ],
            gravity,
        )
        .expect("the thesis arm is valid")
    }

    /// Builds an arm, checking every parameter (link numbers in errors are 1-based).
    pub fn new(links: &[Link], gravity: f64) -> Result<Arm, ArmError> {
        if links.is_empty() || links.len() > MAX_LINKS {
            return Err(ArmError::LinkCount { got: links.len(), max: MAX_LINKS });
        }
        if !gravity.is_finite() {
            return Err(ArmError::BadGravity(gravity));
        }
        for (i, l) in links.iter().enumerate() {
            let link = i + 1;
            let positive = |key, value: f64| {
                if value.is_finite() && value > 0.0 {
                    Ok(())
                } else {
                    Err(ArmError::BadParameter { link, key, expected: "a finite number > 0", value })
                }
            };
            positive("length", l.length)?;
            positive("mass", l.mass)?;
            positive("inertia", l.inertia)?;
            positive("ellipse.a", l.ellipse.a)?;
            positive("ellipse.b", l.ellipse.b)?;
            if !(l.com.is_finite()) {
                return Err(ArmError::BadParameter { link, key: "com", expected: "a finite number", value: l.com });
            }
            if !(l.ellipse.center.is_finite()) {
                return Err(ArmError::BadParameter {
                    link,
                    key: "ellipse.center",
                    expected: "a finite number",
                    value: l.ellipse.center,
                });
            }
            for (key, lim) in [("q", l.q), ("qd", l.qd), ("tau", l.tau)] {
                if lim.lo.is_nan() || lim.hi.is_nan() || lim.lo > lim.hi {
                    return Err(ArmError::BadParameter {
                        link,
                        key,
                        expected: "limits [lo, hi] with lo <= hi",
                        value: lim.lo,
                    });
                }
            }
            if !(l.tau.lo <= 0.0 && l.tau.hi >= 0.0) {
                return Err(ArmError::BadParameter {
                    link,
                    key: "tau",
                    expected: "torque limits that contain 0 (the arm must be able to coast)",
                    value: if l.tau.lo > 0.0 { l.tau.lo } else { l.tau.hi },
                });
            }
        }
        let mut arr = [Link::default(); MAX_LINKS];
        arr[..links.len()].copy_from_slice(links);
        Ok(Arm { n: links.len(), links: arr, gravity })
    }

    /// Number of links.
    #[inline]
    pub fn n(&self) -> usize {
        self.n
    }
    /// The links, base first.
    #[inline]
    pub fn links(&self) -> &[Link] {
        &self.links[..self.n]
    }
    /// Link `i` (0-based).
    #[inline]
    pub fn link(&self, i: usize) -> &Link {
        &self.links[..self.n][i]
    }
    /// Gravitational acceleration along −y (m/s²).
    #[inline]
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// The same arm with another gravity (used by tests and the planner's
    /// gravity-free variants).
    pub fn with_gravity(&self, gravity: f64) -> Arm {
        Arm { gravity, ..self.clone() }
    }
    /// The furthest the tip can be from the base (sum of link lengths).
    pub fn reach(&self) -> f64 {
        self.links().iter().map(|l| l.length).sum()
    }
    /// The closest the tip can come to the base with unlimited joints.
    pub fn inner_reach(&self) -> f64 {
        annulus(self.links().iter().map(|l| l.length)).0
    }
    /// Joint position limits as (lo, hi) joint vectors (entries past n are 0).
    pub fn position_limits(&self) -> (crate::Joints, crate::Joints) {
        self.limit_vectors(|l| l.q)
    }
    /// Joint velocity limits as (lo, hi) joint vectors (entries past n are 0).
    pub fn velocity_limits(&self) -> (crate::Joints, crate::Joints) {
        self.limit_vectors(|l| l.qd)
    }
    /// Torque limits as (lo, hi) joint vectors.
    pub fn torque_limits(&self) -> (crate::Joints, crate::Joints) {
        self.limit_vectors(|l| l.tau)
    }
    fn limit_vectors(&self, which: impl Fn(&Link) -> Limits) -> (crate::Joints, crate::Joints) {
        let mut lo = crate::Joints::zeros();
        let mut hi = crate::Joints::zeros();
        for (i, l) in self.links().iter().enumerate() {
            lo[i] = which(l).lo;
            hi[i] = which(l).hi;
        }
        (lo, hi)
    }
    /// Clamps each torque into its limits (entries past n set to 0).
    pub fn saturate(&self, tau: &crate::Joints) -> crate::Joints {
        let mut out = crate::Joints::zeros();
        for (i, l) in self.links().iter().enumerate() {
            out[i] = if tau[i].is_nan() { 0.0 } else { l.tau.clamp(tau[i]) };
        }
        out
    }
}

/// The annulus `(r_min, r_max)` of distances from the base that the end of a
/// chain of segments with these lengths can reach with unlimited joints.
pub(crate) fn annulus(segments: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let sum: f64 = segments.clone().map(f64::abs).sum();
    let longest = segments.map(f64::abs).fold(0.0, f64::max);
    ((2.0 * longest - sum).max(0.0), sum)
}
