//! [`Transcription::update`]: new problem data in the same structure, for
//! receding-horizon re-solves.

use super::Transcription;
use crate::error::OcpError;
use crate::methods;
use crate::problem::{Effort, GoalPenalty, Ocp};

impl Transcription {
    /// Refreshes the data of the problem without changing its structure, for
    /// receding-horizon re-solves: start state, goal values, weights, penalty,
    /// time offset (reference and obstacle positions at every row's time).
    /// The method, node count, number of links, durations and the *presence*
    /// of the goal parts must be as at build time. Fails with
    /// [`OcpError::StructureChanged`] if an obstacle moved into reach of
    /// a link that had no rows (the passive set changed): rebuild then.
    pub fn update(&mut self, ocp: &Ocp) -> Result<(), OcpError> {
        if ocp.n() != self.n() || (ocp.goal.q.is_some(), ocp.goal.qd.is_some()) != self.built.goal_shape {
            return Err(OcpError::StructureChanged("links or goal parts differ".into()));
        }
        let (_, t_end) = self.interval_span(self.num_intervals() - 1);
        if (t_end - ocp.duration).abs() > 1e-12 * ocp.duration.max(1.0) {
            return Err(OcpError::StructureChanged("duration differs".into()));
        }
        if ocp.obstacles.len() != self.built.num_obstacles {
            return Err(OcpError::StructureChanged(format!(
                "{} obstacles, built for {}",
                ocp.obstacles.len(),
                self.built.num_obstacles
            )));
        }
        // Passive set: every (link, obstacle, interval) now in reach must have
        // rows (always true when every link has rows).
        for j in 0..if self.built.all_links { 0 } else { ocp.obstacles.len() } {
            for link in 0..ocp.n() {
                for k in 0..self.num_intervals() {
                    let (t0, t1) = self.interval_span(k);
                    if ocp.link_active(link, j, t0, t1) && !self.built.active.contains(&(link, j, k)) {
                        return Err(OcpError::StructureChanged(format!(
                            "obstacle {} came into reach of link {} in interval {k}",
                            j + 1,
                            link + 1
                        )));
                    }
                }
            }
        }
        // The Hessian's structure has a q block per running-cost point with a
        // tracking or path-penalty term and the terminal blocks with a goal
        // penalty (`visit_hessian`): switching one on or off would shift
        // every later value into the wrong slot.
        let path = |pen: &Option<GoalPenalty>| pen.is_some_and(|pen| pen.w_path != 0.0);
        let (old_path, new_path) = (path(&self.penalty), path(&ocp.penalty));
        let blocks_differ =
            self.rows.cost.iter().any(|p| (p.r.is_some() || old_path) != (ocp.reference_at(p.t).is_some() || new_path))
                || self.effort_gravity != (ocp.effort == Effort::BeyondGravity && ocp.arm.gravity() != 0.0);
        let ctg = |pen: &Option<GoalPenalty>| pen.is_some_and(|pen| pen.cost_to_go.is_some());
        let terminal_differs = self.rows.terminal.is_some()
            && (self.penalty.is_some() != ocp.penalty.is_some() || ctg(&self.penalty) != ctg(&ocp.penalty));
        if blocks_differ || terminal_differs {
            return Err(OcpError::StructureChanged(
                "the cost's Hessian terms differ (tracking, path penalty or goal penalty switched on or off)".into(),
            ));
        }
        self.w_u = ocp.w_u;
        self.w_e = ocp.w_e;
        self.penalty = ocp.penalty;
        methods::scheme(self.method).set_bounds(&mut self.rows, &self.layout, ocp);
        for i in 0..self.rows.cost.len() {
            let t = self.rows.cost[i].t;
            self.rows.cost[i].r = ocp.reference_at(t).map(|p| [p.x, p.y]);
        }
        // Which points have a tracking term may have changed.
        self.cache.cost_frames_x.clear();
        self.cache.cost_tracking = self.rows.cost.iter().any(|p| p.r.is_some());
        for c in self.rows.clearance.iter_mut() {
            c.obstacle = ocp.obstacle_at(c.obstacle_index, c.t);
        }
        if let Some(d) = self.rows.dmoc.as_mut() {
            d.set_velocities(ocp.start.qd, ocp.goal.qd);
        }
        Ok(())
    }
}
