//! The physical plant: the 5-bar as a rapier2d rigid-body linkage that knows nothing of the
//! core's model.
//!
//! Four dynamic bodies, one per link, each with its frame at the link's proximal joint (the
//! link along its local +x), no colliders. Links 2 and 4 have exactly the given mass, centre
//! of mass and inertia. Links 1 and 3 turn about the fixed axes A and C: their translation
//! is locked, so rapier, which turns a body about its centre of mass, gets their mass on the
//! axis and their inertia about it (the rotor's included), which is all of their dynamics
//! that the rest of the linkage feels; their gravity torque about the axis, which the moved
//! mass would lose, is applied with the motor torque, at the angle each link reaches
//! mid-step. Revolute impulse joints at B and D, and one more at P joining the tips of links
//! 2 and 4: that joint closes the loop, so the engine, not a kinematic formula, keeps the
//! chains together. The motors are pure torques on links 1 and 3 (reacting on the fixed
//! ground), held between [`Plant::set_torque`] calls; friction at A and C is applied on every
//! physics step from the current rates. An external force at P
//! ([`Plant::set_external_force`]) is held the same way.
//!
//! Why it is built so: a rapier step of this linkage is mostly fixed overhead (the pipeline,
//! the island and joint assembly) and then a cost per joint and substep, and rapier's solver
//! has no public entry point below [`PhysicsPipeline::step`]. So the plant
//! - uses three joints where pins at A and C would make five (locked axes are exact for a
//!   link that only turns about a fixed axis);
//! - touches a body only when the load on it changes: any mutable access marks the body
//!   modified, and rapier then rebuilds its joint assembly on the next step;
//! - turns CCD off: with no colliders there is nothing to sweep (the broad and narrow phases
//!   have no public switch, and cost little with nothing in them);
//! - when nothing changes from one step to the next (no friction, gravity or external force:
//!   the loads are held), runs several physics steps of [`Plant::advance`] as one rapier
//!   step of as many times the solver iterations. rapier integrates each iteration as a
//!   substep of the same length either way, so the physics is that of the single steps; what
//!   differs is the f32 rounding where rapier moves each body between its frame and its
//!   centre of mass at a step's ends. rapier's cap on rotation per step (a guard for CCD) is
//!   off, so that it does not depend on how long a step is.

use fivebar_core::{Assembly, FiveBar, Params, wrap_angle};
use nalgebra::{Vector2, Vector4};
use rapier2d::prelude::*;

use crate::SimError;

/// Most physics steps [`Plant::advance`] runs as one rapier step: a link turning fast enough
/// to pass half a turn in that time would fool the count of turns, and spans of more than a
/// few steps gain little.
const MAX_SPAN: u32 = 8;

/// Physics settings of a [`Plant`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantConfig {
    /// Physics step, s: torques and friction are updated once a step. Default 0.5 ms
    /// (2 kHz), the runner's default.
    pub dt: f64,
    /// rapier's solver iterations per step. rapier 0.36 integrates each iteration as a
    /// substep of `dt / solver_iterations`, so the error against an exact model is first
    /// order in `dt / solver_iterations`, and so is the cost. Default 2 (4 kHz integration
    /// at the default step).
    pub solver_iterations: usize,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            dt: 1.0 / 2000.0,
            solver_iterations: 2,
        }
    }
}

/// The plant's state as its sensors (and an all-seeing observer) would read it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// Simulated time, s.
    pub time: f64,
    /// `[θ1, θ3, θ2, θ4]`, rad: the active angles unwrapped (continuous over turns), the
    /// passive angles wrapped to (-π, π].
    pub theta: Vector4<f64>,
    /// `[θ̇1, θ̇3, θ̇2, θ̇4]`, rad/s.
    pub omega: Vector4<f64>,
    /// P, m: the midpoint of the tips of links 2 and 4.
    pub p: Vector2<f64>,
    /// Loop-closure gap: the distance between the tips of links 2 and 4, m.
    pub gap: f64,
}

/// The 5-bar in rapier2d (f32).
pub struct Plant {
    params: Params<f64>,
    gravity: Vector,
    ip: IntegrationParameters,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: DefaultBroadPhase,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    links: [RigidBodyHandle; 4],
    ground: RigidBodyHandle,
    /// Mass times the distance of the centre of mass from the axis, links 1 and 3, kg m:
    /// their gravity torques about A and C.
    moment: Vector2<f64>,
    torque: Vector2<f64>,
    external: ExternalForce,
    time: f64,
    steps: u64,
    // Unwrapped active angles, to count whole turns.
    unwrapped: Vector2<f64>,
}

/// The external force at P and where link 2's centre of mass is, for its lever.
#[derive(Debug, Clone, Copy)]
struct ExternalForce {
    /// Force on P, N, world frame.
    force: Vector2<f64>,
    /// Centre of mass of link 2 (with any payload) along the link from B, m.
    com: f64,
}

impl ExternalForce {
    fn new(link2: MassProperties) -> Self {
        Self {
            force: Vector2::zeros(),
            com: f64::from(link2.local_com.x),
        }
    }
}

impl std::fmt::Debug for Plant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Plant")
            .field("params", &self.params)
            .field("dt", &self.ip.dt)
            .field("time", &self.time)
            .finish_non_exhaustive()
    }
}

/// Mass properties of a link in its proximal joint frame, with an optional point mass at
/// distance `tip` along it and an extra inertia `rotor` (a motor's rotor on the joint axis:
/// a pure inertia, so it adds the same about the centre of mass as about the axis).
fn link_mass(m: f64, com: f64, inertia: f64, point: f64, tip: f64, rotor: f64) -> MassProperties {
    let total = m + point;
    let x = (m * com + point * tip) / total;
    let j = inertia + m * (com - x).powi(2) + point * (tip - x).powi(2) + rotor;
    MassProperties::new(Vector::new(x as f32, 0.0), total as f32, j as f32)
}

impl Plant {
    /// Builds the plant at rest at active angles `theta_a = [θ1, θ3]` (rad) in `assembly`.
    ///
    /// Errors: invalid parameters, a configuration that does not assemble, a non-positive
    /// or non-finite step, zero solver iterations.
    pub fn new(
        params: &Params<f64>,
        theta_a: Vector2<f64>,
        assembly: Assembly,
        config: PlantConfig,
    ) -> Result<Self, SimError> {
        let rig = FiveBar::new(*params)?;
        SimError::setting(fivebar_core::positive("dt", config.dt))?;
        if config.solver_iterations == 0 {
            return Err(SimError::InvalidScenario {
                name: "solver_iterations",
                expected: "an integer >= 1",
                value: 0.0,
            });
        }
        let q = rig.forward_kinematics(theta_a, assembly)?;
        let th = q.theta();
        let p = params;
        let (pay_r, pay_l) = match p.payload_chain {
            fivebar_core::Chain::Right => (p.payload, 0.0),
            fivebar_core::Chain::Left => (0.0, p.payload),
        };
        let [k1, k2, k3, k4] = p.links;
        let v = |x: Vector2<f64>| Vector::new(x.x as f32, x.y as f32);
        let (a, c) = (rig.a(), rig.c());
        // Each body: origin at the proximal joint, rotated to the link's absolute angle.
        let specs = [
            (
                a,
                th[0],
                link_mass(k1.mass, k1.com, k1.inertia, 0.0, 0.0, p.rotor.x),
            ),
            (
                q.b,
                th[0] + th[2],
                link_mass(k2.mass, k2.com, k2.inertia, pay_r, p.l2, 0.0),
            ),
            (
                c,
                th[1],
                link_mass(k3.mass, k3.com, k3.inertia, 0.0, 0.0, p.rotor.y),
            ),
            (
                q.d,
                th[1] + th[3],
                link_mass(k4.mass, k4.com, k4.inertia, pay_l, p.l4, 0.0),
            ),
        ];
        let external = ExternalForce::new(specs[1].2);
        let moment = Vector2::new(specs[0].2, specs[2].2)
            .map(|m| f64::from(m.mass()) * f64::from(m.local_com.x));
        // Links 1 and 3 turn about A and C only: their translation is locked, and so their
        // centre of mass is put on the axis (rapier turns a body about its centre of mass)
        // with the inertia about the axis.
        let mut specs = specs;
        for k in [0, 2] {
            let m = specs[k].2;
            let j = f64::from(m.principal_inertia())
                + f64::from(m.mass()) * f64::from(m.local_com.x).powi(2);
            specs[k].2 = MassProperties::new(Vector::ZERO, m.mass(), j as f32);
        }
        let mut bodies = RigidBodySet::new();
        let ground = bodies.insert(RigidBodyBuilder::fixed().build());
        let links = [0, 1, 2, 3].map(|k| {
            let (origin, angle, mass) = specs[k];
            let axis = k % 2 == 0;
            bodies.insert(
                RigidBodyBuilder::dynamic()
                    .locked_axes(if axis {
                        LockedAxes::TRANSLATION_LOCKED
                    } else {
                        LockedAxes::empty()
                    })
                    .translation(v(origin))
                    .rotation(angle as f32)
                    .can_sleep(false)
                    .allow_fast_rotation(true)
                    .additional_mass_properties(mass)
                    .build(),
            )
        });
        let mut impulse_joints = ImpulseJointSet::new();
        let pin = |p1: Vector2<f64>, p2: Vector2<f64>| {
            RevoluteJointBuilder::new()
                .local_anchor1(v(p1))
                .local_anchor2(v(p2))
                .contacts_enabled(false)
                .build()
        };
        let z = Vector2::zeros();
        let along = |l: f64| Vector2::new(l, 0.0);
        let [h1, h2, h3, h4] = links;
        impulse_joints.insert(h1, h2, pin(along(p.l1), z), true);
        impulse_joints.insert(h3, h4, pin(along(p.l3), z), true);
        impulse_joints.insert(h2, h4, pin(along(p.l2), along(p.l4)), true);

        let ip = IntegrationParameters {
            dt: config.dt as f32,
            num_solver_iterations: config.solver_iterations,
            // No colliders: nothing to sweep.
            max_ccd_substeps: 0,
            ..IntegrationParameters::default()
        };
        Ok(Self {
            params: *params,
            gravity: v(p.gravity),
            ip,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: DefaultBroadPhase::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders: ColliderSet::new(),
            impulse_joints,
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            links,
            ground,
            moment,
            torque: Vector2::zeros(),
            external,
            time: 0.0,
            steps: 0,
            unwrapped: theta_a,
        })
    }

    /// The parameters the plant was built from.
    pub fn params(&self) -> &Params<f64> {
        &self.params
    }

    /// The physics step, s (as rapier holds it, in f32).
    pub fn dt(&self) -> f64 {
        f64::from(self.ip.dt)
    }

    /// Sets the motor torques at A and C, N m; they are held until the next call.
    pub fn set_torque(&mut self, tau: Vector2<f64>) {
        self.torque = tau;
    }

    /// The motor torques in force, N m.
    pub fn torque(&self) -> Vector2<f64> {
        self.torque
    }

    /// Advances one physics step: motor torque minus friction
    /// (`b ω + f sign ω` at A and C, from the rates at the start of the step), then rapier's
    /// solver.
    pub fn step(&mut self) {
        self.span(1);
    }

    /// `n` physics steps with the loads of the first held, as one rapier step of `n dt` and
    /// `n` times the solver iterations: the same substeps.
    fn span(&mut self, n: u32) {
        let pr = &self.params;
        let friction = |w: f64, b: f64, f: f64| {
            let sign = if w > 0.0 {
                1.0
            } else if w < 0.0 {
                -1.0
            } else {
                0.0
            };
            b * w + f * sign
        };
        let [w1, _, w3, _] = self.rates();
        let g = pr.gravity;
        // Gravity on link `link` about its axis, at the angle the link reaches mid-span (the
        // torque is held over the span).
        let gravity = |link: usize, w: f64, moment: f64| {
            if g == Vector2::zeros() {
                return 0.0;
            }
            let a = self.body_angle(link) + w * 0.5 * self.dt() * f64::from(n);
            moment * (a.cos() * g.y - a.sin() * g.x)
        };
        let tau1 = self.torque.x - friction(w1, pr.viscous.x, pr.coulomb.x)
            + gravity(0, w1, self.moment.x);
        let tau3 = self.torque.y - friction(w3, pr.viscous.y, pr.coulomb.y)
            + gravity(2, w3, self.moment.y);
        self.hold_load(0, Vector::ZERO, tau1 as f32);
        self.hold_load(2, Vector::ZERO, tau3 as f32);
        let (force, torque) = self.external_load();
        self.hold_load(1, force, torque);
        let mut ip = self.ip;
        ip.dt *= n as f32;
        ip.num_solver_iterations *= n as usize;
        self.pipeline.step(
            self.gravity,
            &ip,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
        self.steps += u64::from(n);
        // Counting steps keeps the clock exact over long runs.
        self.time = self.steps as f64 * self.dt();
        for (k, link) in [(0, 0), (1, 2)] {
            let a = self.body_angle(link);
            self.unwrapped[k] += wrap_angle(a - self.unwrapped[k]);
        }
    }

    /// How many of the next `n` steps [`Self::advance`] may run as one rapier step: one
    /// unless the loads hold over them (no friction, gravity or external force: they change
    /// from step to step), the substep comes out the same in f32, and neither motor link can
    /// pass half a turn in that time.
    fn span_len(&self, n: u32) -> u32 {
        let z = Vector2::zeros();
        let p = &self.params;
        let steady = p.viscous == z && p.coulomb == z && p.gravity == z;
        if n < 2 || !steady || self.external.force != z {
            return n.min(1);
        }
        let span = n.min(MAX_SPAN);
        let iterations = self.ip.num_solver_iterations as f32;
        let h = self.ip.dt / iterations;
        let h_span = self.ip.dt * span as f32 / (iterations * span as f32);
        let [w1, _, w3, _] = self.rates();
        let turn = w1.abs().max(w3.abs()) * self.dt() * f64::from(span);
        if h_span == h && turn < 0.5 * std::f64::consts::PI {
            span
        } else {
            1
        }
    }

    /// Makes `force` (N, world frame, at the centre of mass) and `torque` (N m) the user load
    /// rapier holds on link `link`, touching the body only if that changes it: any mutable
    /// access marks the body modified, and rapier then rebuilds its joint assembly (colouring
    /// and constraint builders) on the next step.
    fn hold_load(&mut self, link: usize, force: Vector, torque: f32) {
        let h = self.links[link];
        let held = self
            .bodies
            .get(h)
            .is_some_and(|rb| rb.user_force() == force && rb.user_torque() == torque);
        if held {
            return;
        }
        if let Some(rb) = self.bodies.get_mut(h) {
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force(force, true);
            rb.add_torque(torque, true);
        }
    }

    /// Sets the external force acting on P, N, in the world frame (a hand pushing, a wall
    /// pushing back); it is held until the next call, like the torque. It is applied at the
    /// tip of link 2: the loop joint at P passes its share to link 4.
    pub fn set_external_force(&mut self, f: Vector2<f64>) {
        self.external.force = f;
    }

    /// The external force on P in force, N (world frame).
    pub fn external_force(&self) -> Vector2<f64> {
        self.external.force
    }

    /// The external force at the tip of link 2 as rapier takes it on that body: a force at
    /// the centre of mass plus the torque of its lever (N, N m).
    fn external_load(&self) -> (Vector, f32) {
        let f = self.external.force;
        if f == Vector2::zeros() {
            return (Vector::ZERO, 0.0);
        }
        let (l2, com) = (self.params.l2, self.external.com);
        let angle = self.body_angle(1);
        // The body frame sits at B with link 2 along +x: tip at (l2, 0), centre of mass at
        // (com, 0); the lever is their difference, rotated to the world.
        let lever = Vector2::new(angle.cos(), angle.sin()) * (l2 - com);
        let torque = lever.x * f.y - lever.y * f.x;
        (Vector::new(f.x as f32, f.y as f32), torque as f32)
    }

    /// Runs `n` physics steps with the torque held.
    pub fn advance(&mut self, n: u32) {
        let mut left = n;
        while left > 0 {
            let span = self.span_len(left);
            self.span(span);
            left -= span;
        }
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Absolute angle of link `link` (0 to 3), rad.
    fn body_angle(&self, link: usize) -> f64 {
        self.bodies
            .get(self.links[link])
            .map_or(0.0, |b| f64::from(b.rotation().angle()))
    }

    /// Absolute angles of the four bodies, rad, in link order 1..4.
    fn body_angles(&self) -> [f64; 4] {
        [0, 1, 2, 3].map(|k| self.body_angle(k))
    }

    /// Absolute angular rates of the four bodies, rad/s, in link order 1..4.
    fn rates(&self) -> [f64; 4] {
        self.links
            .map(|h| self.bodies.get(h).map_or(0.0, |b| f64::from(b.angvel())))
    }

    fn tip(&self, link: usize, length: f64) -> Vector2<f64> {
        self.bodies
            .get(self.links[link])
            .map_or(Vector2::zeros(), |b| {
                let t = b
                    .position()
                    .transform_point(Vector::new(length as f32, 0.0));
                Vector2::new(f64::from(t.x), f64::from(t.y))
            })
    }

    /// The current state.
    pub fn state(&self) -> PlantState {
        let a = self.body_angles();
        let w = self.rates();
        let (t2, t4) = (self.tip(1, self.params.l2), self.tip(3, self.params.l4));
        PlantState {
            time: self.time,
            theta: Vector4::new(
                self.unwrapped.x,
                self.unwrapped.y,
                wrap_angle(a[1] - a[0]),
                wrap_angle(a[3] - a[2]),
            ),
            omega: Vector4::new(w[0], w[2], w[1] - w[0], w[3] - w[2]),
            p: (t2 + t4) * 0.5,
            gap: (t2 - t4).norm(),
        }
    }
}

/// Hard stops on the motor joints at A and C: the range of each active angle the stops
/// allow, enforced by rapier's joint limits. They are stiff: under a 0.05 N m push on the
/// default rig a stop gives a few 1e-7 rad, near the f32 resolution of the angles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HardStops {
    /// `[min, max]` of θ1 at A, rad, within (-π, π]; `None` for no stop.
    pub a: Option<[f64; 2]>,
    /// `[min, max]` of θ3 at C, rad, within (-π, π]; `None` for no stop.
    pub c: Option<[f64; 2]>,
}

impl Plant {
    /// This plant with hard stops on its motor joints: joints between the ground and links 1
    /// and 3 that only limit their angles (rapier measures them as the links' absolute
    /// angles).
    ///
    /// Errors: a range not inside [-π, π] with min < max, or one that does not hold the
    /// current angle (the stop would kick the link on the first step).
    pub fn with_stops(mut self, stops: HardStops) -> Result<Self, SimError> {
        let theta = self.state().theta;
        let [h1, _, h3, _] = self.links;
        for (name, range, body, angle) in [
            ("stops.a", stops.a, h1, theta.x),
            ("stops.c", stops.c, h3, theta.y),
        ] {
            let Some([lo, hi]) = range else { continue };
            let pi = std::f64::consts::PI;
            let inside = lo.is_finite() && hi.is_finite() && -pi <= lo && lo < hi && hi <= pi;
            if !inside {
                return Err(SimError::InvalidScenario {
                    name,
                    expected: "a range [min, max] inside [-pi, pi] with min < max",
                    value: if lo.is_finite() { hi } else { lo },
                });
            }
            let a = wrap_angle(angle);
            if !(lo..=hi).contains(&a) {
                return Err(SimError::InvalidScenario {
                    name,
                    expected: "a range that holds the starting angle",
                    value: a,
                });
            }
            // A joint that only limits the angle: the link's axis needs no pin.
            let mut stop = GenericJointBuilder::new(JointAxesMask::empty())
                .contacts_enabled(false)
                .build();
            stop.set_limits(JointAxis::AngX, [lo as f32, hi as f32]);
            self.impulse_joints.insert(self.ground, body, stop, true);
        }
        Ok(self)
    }
}
