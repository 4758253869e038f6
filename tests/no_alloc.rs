//! After set-up, FK, the Jacobian, the whole-body Jacobian update and the
//! collision distance pass allocate nothing: a counting global allocator sees
//! zero allocations over many calls.

mod collision_support;
mod kinematics_support;
mod long_chain_support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use kinematics_support::{ALL_CHAINS, configurations};
use whole_body_servo::kinematics::CollisionWorkspace;
use whole_body_servo::kinematics::{
    ChainWorkspace, ExtendedJacobian, compute_forward_kinematics, compute_jacobian,
};
use whole_body_servo::model::{BaseKind, CollisionModel, CollisionShape, Obstacle, RobotConfig};

/// The system allocator, counting allocations made by the current thread
/// (the test harness allocates on its own threads meanwhile).
struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread-local may already be gone while a thread exits.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is forwarded unchanged to `System`; counting touches
// only a const-initialised thread-local `Cell`, which never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn the_counter_sees_allocations() {
    // The instrument itself: a Vec allocation must be counted.
    let n = allocations_during(|| {
        let v = std::hint::black_box(vec![1.0_f64; 16]);
        drop(v);
    });
    assert_eq!(n, 1);
}

#[test]
fn fk_jacobian_and_extended_jacobian_allocate_nothing() {
    for case in ALL_CHAINS {
        let chain = case.chain();
        let qs = configurations(&chain, 200, 11);
        let mut ws = ChainWorkspace::new(&chain);
        let mut omni = ExtendedJacobian::new(chain.dof(), BaseKind::Omnidirectional);
        let mut differential = ExtendedJacobian::new(chain.dof(), BaseKind::Differential);
        let mut checksum = 0.0;
        let n = allocations_during(|| {
            for _ in 0..5 {
                for q in &qs {
                    let pose = compute_forward_kinematics(&chain, &mut ws, q).unwrap();
                    checksum += pose.translation.x;
                    let (pose, jacobian) = compute_jacobian(&chain, &mut ws, q).unwrap();
                    let p = pose.translation.vector;
                    checksum += omni.update(jacobian, &p).unwrap()[(0, 0)];
                    checksum += differential.update(jacobian, &p).unwrap()[(1, 0)];
                }
            }
        });
        assert_eq!(
            n, 0,
            "{}: {n} allocations in 1000 FK + Jacobian + update calls",
            case.name
        );
        assert!(checksum.is_finite());
    }
}

#[test]
fn the_collision_distance_pass_allocates_nothing() {
    let config =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (model, chain) = config.load_chain().unwrap();
    let collision =
        CollisionModel::new(&model, &chain, &config.collision_options().unwrap()).unwrap();
    let pose = |x, y, z| nalgebra::IsometryMatrix3::translation(x, y, z);
    // A table in reach of the arm, a post beside it and the floor.
    let obstacles = [
        Obstacle::new(
            "table",
            CollisionShape::Box {
                size: [0.6, 1.0, 0.04],
            },
            pose(0.6, 0.3, 0.6),
        )
        .unwrap(),
        Obstacle::new(
            "post",
            CollisionShape::Cylinder {
                radius: 0.05,
                length: 1.5,
            },
            pose(0.3, 0.7, 0.75),
        )
        .unwrap(),
        Obstacle::new("floor", CollisionShape::Plane, pose(0.0, 0.0, 0.0)).unwrap(),
    ];
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::Omnidirectional, obstacles.len());
    // Collision-free configurations (an overlap of two boxes takes parry's EPA,
    // which allocates; the controller keeps the robot out of those).
    let qs: Vec<Vec<f64>> = configurations(&chain, 400, 5)
        .into_iter()
        .filter(|q| {
            ws.compute_clearance(&collision, q, &obstacles)
                .unwrap()
                .min_distance
                > 0.0
        })
        .take(200)
        .collect();
    assert!(
        qs.len() >= 100,
        "{} collision-free configurations",
        qs.len()
    );
    let (mut pairs, mut checksum) = (0, 0.0);
    let n = allocations_during(|| {
        for _ in 0..5 {
            for q in &qs {
                let found = ws
                    .compute_proximities(&collision, q, &obstacles, 0.1)
                    .unwrap();
                pairs += found.len();
                for (p, row) in ws.damper_rows() {
                    checksum += p.distance + row[0];
                }
            }
        }
    });
    assert_eq!(n, 0, "{n} allocations in {} distance passes", 5 * qs.len());
    assert!(pairs > 5 * qs.len(), "only {pairs} close pairs");
    assert!(checksum.is_finite());
}

/// TIAGo: mesh hulls beside primitives, bodies below passive joints (the head turned, a
/// finger closed between passes), a table in reach.
#[test]
fn the_collision_distance_pass_allocates_nothing_with_meshes_and_passive_joints() {
    let collision = collision_support::tiago_collision();
    let chain = collision.chain().clone();
    let obstacles = [Obstacle::new(
        "table",
        CollisionShape::Box {
            size: [0.8, 1.2, 0.04],
        },
        nalgebra::IsometryMatrix3::translation(0.75, 0.0, 0.7),
    )
    .unwrap()];
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::Differential, obstacles.len());
    let qs: Vec<Vec<f64>> = configurations(&chain, 400, 7)
        .into_iter()
        .filter(|q| {
            ws.compute_clearance(&collision, q, &obstacles)
                .unwrap()
                .min_distance
                > 0.0
        })
        .take(100)
        .collect();
    assert!(qs.len() >= 50, "{} collision-free configurations", qs.len());
    let index = |name: &str| {
        collision
            .passive_joints()
            .iter()
            .position(|j| j.name() == name)
            .unwrap()
    };
    let mut passive = collision.default_passive_positions();
    let (head, finger) = (index("head_1_joint"), index("hand_index_flex_1_joint"));
    let (mut pairs, mut checksum) = (0, 0.0);
    let n = allocations_during(|| {
        for (k, q) in qs.iter().enumerate() {
            passive[head] = 0.01 * k as f64 - 0.5;
            passive[finger] = 0.005 * k as f64;
            ws.set_passive_positions(&collision, &passive).unwrap();
            let found = ws
                .compute_proximities(&collision, q, &obstacles, 0.1)
                .unwrap();
            pairs += found.len();
            for (p, row) in ws.damper_rows() {
                checksum += p.distance + row[0];
            }
        }
    });
    assert_eq!(n, 0, "{n} allocations in {} distance passes", qs.len());
    assert!(pairs > qs.len(), "only {pairs} close pairs");
    assert!(checksum.is_finite());
}

/// MBot (robots/mbot.yaml), its chain and config/mbot.yaml's parameters with arm + base
/// mode and `solver: dense`.
fn mbot_dense_arm_base() -> (
    RobotConfig,
    whole_body_servo::model::Chain,
    whole_body_servo::control::ControlParams,
) {
    use whole_body_servo::control::{ControlParams, Mode, SolverKind};
    let config =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = config.load_chain().unwrap();
    let mut params = ControlParams::from_yaml_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"),
        &chain,
    )
    .unwrap();
    params.mode = Mode::ArmBase;
    params.solver = SolverKind::Dense;
    (config, chain, params)
}

/// With `solver: dense`, a steady closed-loop tick (no repulsion-zone change, no posture
/// plan) allocates nothing: the program's refill, the dense solver and the command.
/// (Clarabel's `solve` allocates inside the crate; a tick with it is not checked here.)
#[test]
fn a_steady_dense_tick_allocates_nothing() {
    use nalgebra::{Isometry3, Translation3};
    use whole_body_servo::control::Controller;
    let (config, chain, params) = mbot_dense_arm_base();
    let dt = params.dt();
    let mut q = config.configuration("pregrasp", &chain).unwrap();
    let mut ctl = Controller::new(chain.clone(), params).unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    let tip = compute_forward_kinematics(&chain, &mut ws, &q)
        .unwrap()
        .translation
        .vector;
    // A goal 15 cm ahead, followed for 20 ticks (the base stays put: the goal in the
    // base frame is fixed, so no re-planning), then 10 ticks counted.
    let goal = Isometry3::from_parts(
        Translation3::new(tip.x + 0.15, tip.y, tip.z),
        Default::default(),
    );
    let step = |ctl: &mut Controller, q: &mut Vec<f64>| {
        let out = ctl.tick(q, &goal, None);
        assert!(out.status.is_ok(), "{:?}", out.status);
        assert_eq!(out.solver_fallbacks, 0);
        for (qi, v) in q.iter_mut().zip(&out.joint_velocities) {
            *qi += v * dt;
        }
    };
    for _ in 0..20 {
        step(&mut ctl, &mut q);
    }
    let mut counted = Vec::new();
    for _ in 0..10 {
        counted.push(allocations_during(|| step(&mut ctl, &mut q)));
    }
    assert!(
        counted.iter().all(|n| *n == 0),
        "allocations per tick: {counted:?}"
    );
}

/// With `solver: dense`, whole closed-loop ticks allocate nothing — planning ticks
/// included: a low goal 0.9 m ahead (arm + omnidirectional base, from pregrasp) stalls the
/// tracking, the IK posture planner searches over several ticks (arm, then whole body)
/// and the robot follows the whole-body plan to the goal. Every tick is counted, from the
/// first (after one warm-up tick) to the one that reaches the goal; the post is fixed in
/// the base frame (the scene is not refreshed, which the controller's caller does).
#[test]
fn closed_loop_ticks_allocate_nothing_while_the_planner_searches() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use whole_body_servo::control::Controller;
    use whole_body_servo::kinematics::planar_pose;
    let (config, chain, mut params) = mbot_dense_arm_base();
    params.base_kind = BaseKind::Omnidirectional;
    let dt = params.dt();
    let limits = chain.position_limits();
    let mut q = config.configuration("pregrasp", &chain).unwrap();
    // Self-collision on (robots/mbot.yaml) and a post behind the robot: the planner vets
    // every IK solution and path with the collision pass, the whole-body ones with the
    // obstacles moved to the planned base pose.
    let (model, _) = config.load_chain().unwrap();
    let collision =
        CollisionModel::new(&model, &chain, &config.collision_options().unwrap()).unwrap();
    let mut ctl = Controller::with_collision_model(chain.clone(), params, collision).unwrap();
    let post = Obstacle::new(
        "post",
        CollisionShape::Cylinder {
            radius: 0.05,
            length: 1.5,
        },
        nalgebra::IsometryMatrix3::translation(-0.8, 0.0, 0.75),
    )
    .unwrap();
    ctl.obstacles_mut().unwrap().push(post);
    // From the base-front experiment (seed 1): the base stops where the arm alone
    // cannot reach down to the goal.
    let world_goal = Isometry3::from_parts(
        Translation3::new(0.902_016_219, 0.012_137_665, 0.378_798_369),
        UnitQuaternion::from_euler_angles(-2.280_758_565, -1.541_582_320, 2.617_552_199),
    );
    let mut base = Isometry3::identity();
    let (mut searching, mut planned, mut ticks) = (0, 0, 0);
    let mut allocating = Vec::new();
    let mut reached = false;
    for tick in 0..6000 {
        let goal = base.inverse() * world_goal;
        let n = allocations_during(|| {
            ctl.tick(&q, &goal, None);
        });
        let out = ctl.output();
        assert!(out.status.is_ok(), "tick {tick}: {:?}", out.status);
        assert_eq!(out.solver_fallbacks, 0, "tick {tick}");
        if tick > 0 && n > 0 {
            allocating.push((tick, n, ctl.output().ik_searching));
        }
        ticks += 1;
        searching += usize::from(out.ik_searching);
        planned += usize::from(out.ik_plan_held);
        if out.within_tolerance {
            reached = true;
            break;
        }
        for (i, qi) in q.iter_mut().enumerate() {
            *qi = (*qi + out.joint_velocities[i] * dt).clamp(limits[i].lower, limits[i].upper);
        }
        base *= planar_pose(out.base_velocity.map(|v| v * dt));
    }
    assert!(reached, "the goal was not reached in {ticks} ticks");
    assert!(
        searching >= 2 && planned > 0,
        "{searching} searching ticks, {planned} ticks with a plan: the planner was not exercised"
    );
    assert!(
        allocating.is_empty(),
        "ticks that allocated (tick, allocations) of {ticks}: {allocating:?}"
    );
}

/// A program of 20 decision variables (more than any fixed-size scratch would hold)
/// allocates nothing either, on ticks whose damper rows conflict inside the acceleration
/// box and yield (`long_chain_support`: a sphere braking into a corner).
#[test]
fn ticks_of_a_twenty_variable_program_at_a_row_conflict_allocate_nothing() {
    use nalgebra::{Isometry3, Translation3};
    use whole_body_servo::control::SolverKind;
    let (chain, mut ctl) = long_chain_support::controller(SolverKind::Dense);
    assert_eq!(ctl.decision_dof(), 20);
    let dt = ctl.params().dt();
    let goal = Isometry3::from_parts(
        Translation3::new(1.0, 0.0, long_chain_support::HEIGHT),
        Default::default(),
    );
    let mut q = vec![0.0; chain.dof()];
    let mut counted = Vec::new();
    let mut conflict_ticks = 0;
    for tick in 0..20 {
        let n = allocations_during(|| {
            ctl.tick(&q, &goal, None);
        });
        let out = ctl.output();
        assert!(out.status.is_ok(), "tick {tick}: {:?}", out.status);
        // More yields than rows: the conflict stage yielded rows again.
        conflict_ticks += usize::from(out.collision_rows_yielded > out.collision_rows);
        if tick > 0 {
            counted.push(n);
        }
        for (qi, v) in q.iter_mut().zip(&out.joint_velocities) {
            *qi += v * dt;
        }
    }
    assert!(
        conflict_ticks >= 3,
        "{conflict_ticks} ticks at a row conflict"
    );
    assert!(
        counted.iter().all(|n| *n == 0),
        "allocations per tick: {counted:?}"
    );
}
