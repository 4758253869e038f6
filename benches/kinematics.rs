//! Kinematics speed: FK, the geometric Jacobian and the whole-body (extended)
//! Jacobian of MBot's 7-DoF controller chain `base_link → left_arm_virtual_endeffector`,
//! Rust and (with `--features kdl`) orocos KDL through `kdl_shim`, in the same run.
//!
//! ```text
//! cargo bench --features kdl --bench kinematics
//! ```
//!
//! Each iteration evaluates the next of 256 seeded configurations inside the
//! joint limits. The KDL figures include the shim's copies of `q` in and of
//! the results out (≈ 20 doubles), as any caller of KDL pays them.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::kinematics::{
    ChainWorkspace, ExtendedJacobian, compute_forward_kinematics, compute_jacobian,
};
use whole_body_servo::model::{BaseKind, Chain, RobotModel};

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf");
const ROOT: &str = "base_link";
const TIP: &str = "left_arm_virtual_endeffector";
const CONFIGURATIONS: usize = 256;

fn configurations(chain: &Chain) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let limits = chain.position_limits();
    (0..CONFIGURATIONS)
        .map(|_| {
            limits
                .iter()
                .map(|l| rng.random_range(l.lower..=l.upper))
                .collect()
        })
        .collect()
}

/// Cycles through the configurations.
struct Cycle<'a> {
    qs: &'a [Vec<f64>],
    next: usize,
}

impl<'a> Cycle<'a> {
    fn new(qs: &'a [Vec<f64>]) -> Self {
        Self { qs, next: 0 }
    }

    fn next_q(&mut self) -> &'a [f64] {
        let q = &self.qs[self.next];
        self.next = (self.next + 1) % self.qs.len();
        q
    }
}

fn kinematics(c: &mut Criterion) {
    let model = RobotModel::from_urdf_file(URDF).expect("MBot URDF");
    let chain = model.chain(ROOT, TIP).expect("MBot chain");
    let qs = configurations(&chain);
    let mut ws = ChainWorkspace::new(&chain);
    let mut extended = ExtendedJacobian::new(chain.dof(), BaseKind::Omnidirectional);
    #[cfg(feature = "kdl")]
    let mut kdl = {
        let text = std::fs::read_to_string(URDF).expect("MBot URDF");
        kdl_shim::KdlChain::from_urdf_str(&text, ROOT, TIP).expect("KDL chain")
    };
    #[cfg(feature = "kdl")]
    let mut kdl_jacobian = nalgebra::Matrix6xX::<f64>::zeros(chain.dof());

    let mut fk = c.benchmark_group("fk");
    let mut cycle = Cycle::new(&qs);
    fk.bench_function("rust", |b| {
        b.iter(|| {
            let q = black_box(cycle.next_q());
            *compute_forward_kinematics(&chain, &mut ws, q).unwrap()
        })
    });
    #[cfg(feature = "kdl")]
    fk.bench_function("kdl", |b| {
        b.iter(|| kdl.forward_kinematics(black_box(cycle.next_q())).unwrap())
    });
    fk.finish();

    let mut jacobian = c.benchmark_group("jacobian");
    jacobian.bench_function("rust", |b| {
        b.iter(|| {
            let q = black_box(cycle.next_q());
            let (_, j) = compute_jacobian(&chain, &mut ws, q).unwrap();
            black_box(j[(0, 0)]);
        })
    });
    #[cfg(feature = "kdl")]
    jacobian.bench_function("kdl", |b| {
        b.iter(|| {
            let q = black_box(cycle.next_q());
            kdl.jacobian_into(q, kdl_jacobian.as_mut_slice()).unwrap();
            black_box(kdl_jacobian[(0, 0)]);
        })
    });
    jacobian.finish();

    // Whole-body Jacobian (paper eq. 3, omnidirectional base: 7 + 3 columns):
    // arm Jacobian plus tip pose, then the base columns.
    let mut ext = c.benchmark_group("extended_jacobian");
    ext.bench_function("rust", |b| {
        b.iter(|| {
            let q = black_box(cycle.next_q());
            let (pose, j) = compute_jacobian(&chain, &mut ws, q).unwrap();
            let m = extended.update(j, &pose.translation.vector).unwrap();
            black_box(m[(0, 9)]);
        })
    });
    #[cfg(feature = "kdl")]
    ext.bench_function("kdl", |b| {
        b.iter(|| {
            let q = black_box(cycle.next_q());
            let pose = kdl.forward_kinematics(q).unwrap();
            kdl.jacobian_into(q, kdl_jacobian.as_mut_slice()).unwrap();
            let tip = nalgebra::Vector3::from(pose.position);
            let m = extended.update(&kdl_jacobian, &tip).unwrap();
            black_box(m[(0, 9)]);
        })
    });
    ext.finish();
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
