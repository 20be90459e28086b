//! Property tests over random kinematic trees: depth-first order, nq/nv counts, Jacobian residuals.

use deorbit_kinematics::{
    ChaserBuilder, JointKind, JointSpec, KinematicsWorkspace, RigidInertia, RootJoint,
};
use faer::Mat;
use nalgebra::{Isometry3, Matrix3, Vector3};
use proptest::prelude::*;

use crate::common::{Rng as SeedRng, pose_rate_fd, random_q};

#[derive(Debug, Clone)]
struct TreeCase {
    parents: Vec<usize>,
    kinds: Vec<u8>,
    order: Vec<usize>,
    seed: u64,
    root: u8,
}

fn tree_case() -> impl Strategy<Value = TreeCase> {
    (2usize..9).prop_flat_map(|n| {
        (
            (1..n).map(|i| 0..i).collect::<Vec<_>>(),
            prop::collection::vec(0u8..4, n - 1),
            Just((0..n - 1).collect::<Vec<_>>()).prop_shuffle(),
            any::<u64>(),
            0u8..2,
        )
            .prop_map(|(parents, kinds, order, seed, root)| TreeCase {
                parents,
                kinds,
                order,
                seed,
                root,
            })
    })
}

fn build(case: &TreeCase) -> (ChaserBuilder, Vec<JointSpec>) {
    let mut rng = SeedRng::new(case.seed);
    let n = case.parents.len() + 1;
    let mut b = ChaserBuilder::new("random");
    for i in 0..n {
        let m = if i == 0 { 50.0 } else { rng.uniform(0.5, 5.0) };
        // Principal moments of a solid box of random sides (always physical).
        let (a, bb, cc) = (
            rng.uniform(0.1, 1.0),
            rng.uniform(0.1, 1.0),
            rng.uniform(0.1, 1.0),
        );
        let d = Vector3::new(bb * bb + cc * cc, a * a + cc * cc, a * a + bb * bb) / 12.0 * 10.0;
        let c = Vector3::new(
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
        );
        b = b.link(
            format!("l{i}"),
            RigidInertia::new(m, c, Matrix3::from_diagonal(&(d * m * 0.1))),
        );
    }
    let mut joints = Vec::new();
    for (k, &p) in case.parents.iter().enumerate() {
        let kind = match case.kinds[k] {
            0 | 1 => JointKind::Revolute,
            2 => JointKind::Prismatic,
            _ => JointKind::Fixed,
        };
        let origin = Isometry3::new(
            Vector3::new(
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
            ),
            Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            ),
        );
        let axis = Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        ) + Vector3::z();
        joints.push(JointSpec {
            name: format!("j{}", k + 1),
            kind,
            parent: format!("l{p}"),
            child: format!("l{}", k + 1),
            origin,
            axis,
        });
    }
    let doc: Vec<JointSpec> = case.order.iter().map(|&i| joints[i].clone()).collect();
    for j in &doc {
        b = b.joint(j.clone());
    }
    (b, doc)
}

fn dfs(link: &str, doc: &[JointSpec], out: &mut Vec<String>) {
    for j in doc.iter().filter(|j| j.parent == link) {
        if j.kind != JointKind::Fixed {
            out.push(j.name.clone());
        }
        dfs(&j.child, doc, out);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_trees_have_depth_first_order_counts_and_exact_jacobians(case in tree_case()) {
        let (builder, doc) = build(&case);
        let root = if case.root == 0 { RootJoint::Free } else { RootJoint::Fixed };
        let model = builder.build(root).unwrap();
        let mut expected = Vec::new();
        dfs("l0", &doc, &mut expected);
        let names: Vec<String> = model.joint_names().iter().map(|s| s.to_string()).collect();
        prop_assert_eq!(&names, &expected);
        let movable = case.kinds.iter().filter(|&&k| k < 3).count();
        prop_assert_eq!(model.nv(), root.base_dofs() + movable);
        prop_assert_eq!(model.nq(), root.base_coords() + movable);
        for (i, b) in model.bodies().iter().enumerate().skip(1) {
            prop_assert!(b.parent.unwrap() < i);
        }
        // J_v of every link frame against finite differences.
        let mut rng = SeedRng::new(case.seed ^ 0xABCD);
        let q = random_q(&model, &mut rng);
        let mut ws = KinematicsWorkspace::new(&model);
        ws.update_configuration(&model, &q);
        let mut j = Mat::<f64>::zeros(6, model.nv());
        for link in model.link_names() {
            let ee = model.end_effector(link, Isometry3::translation(0.1, -0.2, 0.3)).unwrap();
            ws.ee_jacobian(&model, &ee, j.as_mut());
            for c in 0..model.nv() {
                let mut e = vec![0.0; model.nv()];
                e[c] = 1.0;
                let fd = pose_rate_fd(&model, &ee, &q, &e, 1e-6);
                for r in 0..6 {
                    prop_assert!((j[(r, c)] - fd[r]).abs() < 1e-7, "J[{},{}] {} vs {}", r, c, j[(r, c)], fd[r]);
                }
            }
        }
    }
}
