//! The shapes of a 3-D view: URDF visuals as given, documented fallbacks for meshes that are
//! missing, unreadable or in a format viewers do not read, inertia boxes.

use deorbit::scenario::ScenarioFile;
use deorbit::visuals::{Shape, chaser_visuals, check_mesh, inertia_box, resolve_mesh, target_box};
use std::path::Path;

#[test]
fn a_box_from_its_own_inertia_is_that_box() {
    let (m, a, b, c) = (12.0, 0.3, 0.5, 0.7);
    let i = |x: f64, y: f64| m * (x * x + y * y) / 12.0;
    let s = inertia_box(m, &[i(b, c), i(a, c), i(a, b)]);
    for (got, want) in s.iter().zip([a, b, c]) {
        assert!((got - want).abs() < 1e-12, "{s:?}");
    }
    // Moments no box has (a triangle inequality broken): a cube of the mass at 1000 kg/m^3.
    let cube = inertia_box(1000.0, &[1.0, 1.0, 5.0]);
    assert_eq!(cube, [1.0, 1.0, 1.0]);
}

#[test]
fn the_examples_draw_every_body_and_say_why_they_fall_back() {
    for (example, bodies) in [
        ("examples/ur5_spatial.toml", 7),
        ("examples/kinova_spatial.toml", 7),
        ("examples/paper_planar.toml", 4),
    ] {
        let text = std::fs::read_to_string(example).unwrap();
        let file = ScenarioFile::parse(&text, example).unwrap();
        let s = file
            .build(Path::new("examples"), example)
            .unwrap()
            .into_scenario();
        let v = chaser_visuals(&file, Path::new("examples"), &s.chaser);
        assert_eq!(s.chaser.bodies().len(), bodies, "{example}");
        for b in 0..bodies {
            assert!(
                v.iter().any(|x| x.body == b),
                "{example}: body {b} is not drawn"
            );
        }
        // No meshes ship with the project: without a mesh path every URDF mesh falls back,
        // saying why.
        for x in v.iter().filter(|x| x.note.is_some()) {
            assert!(!matches!(x.shape, Shape::Mesh { .. }), "{x:?}");
        }
        if example.contains("ur5") {
            let n = v
                .iter()
                .filter_map(|x| x.note.as_deref())
                .find(|n| n.contains(".dae"))
                .expect("a .dae note");
            assert!(n.contains("not found (give chaser.mesh_path"), "{n}");
            // The base: its inertia box. The bus alone (500 kg, 187.5 kg m^2 about each axis) is
            // a 1.5 m cube; body 0 also carries the arm's 4 kg base link, off centre.
            let base = v
                .iter()
                .find(|x| x.body == 0 && matches!(x.shape, Shape::Box { .. }))
                .unwrap();
            let Shape::Box { size } = base.shape else {
                unreachable!()
            };
            assert!(size.iter().all(|s| (s - 1.5).abs() < 0.02), "{size:?}");
        }
    }
}

/// A package under `dir` with a readable STL and a corrupt one (`mypkg/meshes/`) and an empty
/// `mypkg/urdf/` folder, which it returns.
fn mesh_package(dir: &Path) -> std::path::PathBuf {
    let pkg = dir.join("mypkg").join("meshes");
    std::fs::create_dir_all(&pkg).unwrap();
    let urdf_dir = dir.join("mypkg").join("urdf");
    std::fs::create_dir_all(&urdf_dir).unwrap();
    std::fs::write(
        pkg.join("link.stl"),
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n\
          endloop\nendfacet\nendsolid x\n",
    )
    .unwrap();
    // Bytes that are no STL at all (a mesh exported wrong, a Git LFS pointer).
    std::fs::write(
        pkg.join("corrupt.stl"),
        b"version https://git-lfs.github.com/spec/v1\noid sha256:00\nsize 12\n",
    )
    .unwrap();
    urdf_dir
}

#[test]
fn meshes_are_found_read_or_replaced() {
    let dir = std::env::temp_dir().join(format!("deorbit_visuals_{}", std::process::id()));
    let urdf_dir = mesh_package(&dir);
    // package:// found above the URDF's folder, a relative path, and a missing one.
    assert_eq!(
        resolve_mesh("package://mypkg/meshes/link.stl", &urdf_dir),
        Some(dir.join("mypkg").join("meshes").join("link.stl"))
    );
    assert!(resolve_mesh("../meshes/link.stl", &urdf_dir).is_some());
    assert!(resolve_mesh("package://mypkg/meshes/none.stl", &urdf_dir).is_none());
    // A chaser whose links have a found STL, a missing GLB, a DAE, a corrupt STL and a box.
    let urdf = r#"<robot name="r">
      <link name="base"><inertial><mass value="10"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
        <visual><geometry><box size="0.2 0.3 0.4"/></geometry></visual></link>
      <link name="a"><inertial><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
        <visual><geometry><mesh filename="package://mypkg/meshes/link.stl"/></geometry></visual>
        <visual><geometry><mesh filename="package://mypkg/meshes/gone.glb"/></geometry></visual>
        <visual><geometry><mesh filename="package://mypkg/meshes/link.dae"/></geometry></visual>
        <visual><geometry><mesh filename="package://mypkg/meshes/corrupt.stl"/></geometry></visual></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    </robot>"#;
    std::fs::write(urdf_dir.join("r.urdf"), urdf).unwrap();
    let text = format!(
        "name = \"v\"\n[chaser]\nurdf = \"{}\"\nroot = \"free\"\nee_link = \"a\"\n[chaser.initial]\nq = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]\n",
        urdf_dir.join("r.urdf").display()
    );
    let file: ScenarioFile = toml::from_str(&(text + TAIL)).unwrap();
    let model = deorbit::kinematics::ChaserModel::from_urdf_file(
        urdf_dir.join("r.urdf"),
        deorbit::kinematics::RootJoint::Free,
    )
    .unwrap();
    let v = chaser_visuals(&file, Path::new("."), &model);
    let on_a: Vec<_> = v.iter().filter(|x| x.link == "a").collect();
    assert_eq!(on_a.len(), 4);
    assert!(
        matches!(&on_a[0].shape, Shape::Mesh { path, .. } if path.ends_with("link.stl"))
            && on_a[0].note.is_none()
    );
    assert!(
        on_a[1].note.as_deref().unwrap().contains("not found"),
        "{:?}",
        on_a[1]
    );
    assert!(
        on_a[2].note.as_deref().unwrap().contains(".dae"),
        "{:?}",
        on_a[2]
    );
    let corrupt = on_a[3].note.as_deref().unwrap();
    assert!(
        corrupt.contains("corrupt.stl") && corrupt.contains("unreadable: not an STL file"),
        "{corrupt}"
    );
    assert!(matches!(
        on_a[3].shape,
        Shape::Capsule { .. } | Shape::Sphere { .. }
    ));
    assert!(v.iter().any(|x| x.link == "base"
        && x.shape
            == Shape::Box {
                size: [0.2, 0.3, 0.4]
            }));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mesh_bytes_are_checked_before_they_are_trusted() {
    // Binary STL: the header's triangle count must give the length exactly.
    let mut stl = vec![0u8; 84 + 50];
    stl[80] = 1;
    assert_eq!(check_mesh("stl", &stl), Ok(()));
    assert!(check_mesh("stl", &stl[..120]).is_err());
    stl[80] = 0;
    assert!(check_mesh("stl", &stl[..84]).is_err(), "zero triangles");
    assert!(check_mesh("stl", b"solid empty\nendsolid empty\n").is_err());
    // OBJ needs a vertex and a face.
    assert_eq!(
        check_mesh("obj", b"# tri\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
        Ok(())
    );
    assert!(check_mesh("obj", b"v 0 0 0\n").is_err());
    assert!(
        check_mesh("obj", &[0xff, 0xfe, 0x00])
            .unwrap_err()
            .contains("UTF-8")
    );
    // GLB: magic, version 2, length.
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend(12u32.to_le_bytes());
    assert_eq!(check_mesh("glb", &glb), Ok(()));
    glb.push(0);
    assert!(check_mesh("glb", &glb).unwrap_err().contains("12 bytes"));
    assert!(check_mesh("glb", b"GLTF").is_err());
    // glTF: JSON with an asset member.
    assert_eq!(
        check_mesh("gltf", br#"{"asset": {"version": "2.0"}}"#),
        Ok(())
    );
    assert!(
        check_mesh("gltf", br#"{"scenes": []}"#)
            .unwrap_err()
            .contains("asset")
    );
    assert!(check_mesh("gltf", b"<xml/>").unwrap_err().contains("JSON"));
    assert!(check_mesh("dae", b"<COLLADA/>").is_err());
}

/// The rest of a scenario file around a chaser (the visuals read only the chaser table).
const TAIL: &str = r#"
[target]
mass = 1.0
inertia_diag = [1.0, 1.0, 1.0]
position = [1.0, 0.0, 0.0]
[contact]
l0 = 0.1
k_e = 1000.0
[design]
zeta_f = 1.0
omega_nf = 0.6
k_d = 100.0
f_d = 0.1
[trajectory]
duration = 10.0
[simulation]
duration = 1.0
"#;

#[test]
fn the_target_is_its_size_or_its_inertia_box() {
    let text = std::fs::read_to_string("examples/ur5_spatial.toml").unwrap();
    let file = ScenarioFile::parse(&text, "t").unwrap();
    // 100 kg, 50 kg m^2 about each axis: a cube of sqrt(6 * 50 / 100) = 1.732 m.
    assert!(
        target_box(&file)
            .iter()
            .all(|s| (s - 3f64.sqrt()).abs() < 1e-12)
    );
    let sized = text.replace("mass = 100.0", "mass = 100.0\nsize = [1.0, 1.2, 0.8]");
    let f = ScenarioFile::parse(&sized, "t").unwrap();
    assert_eq!(target_box(&f), [1.0, 1.2, 0.8]);
    f.build(Path::new("examples"), "t").unwrap().into_scenario();
    let bad = text.replace("mass = 100.0", "mass = 100.0\nsize = [1.0, 0.0, 0.8]");
    let err = ScenarioFile::parse(&bad, "t")
        .unwrap()
        .build(Path::new("examples"), "t")
        .unwrap_err();
    assert!(err.to_string().contains("target.size"), "{err}");
}

/// With the example-robot-data meshes on the mesh search path (`../shared/models`, beside the
/// clone), every UR5 and Kinova link is drawn from its COLLADA visual mesh: each file read whole
/// into triangles with its materials' colours, and the UR5's upper arm and forearm as long as
/// the arm's own link lengths (0.425 m and 0.392 m between their joints, plus the joint housings).
#[test]
fn with_the_mesh_path_the_arms_are_drawn_from_their_collada_meshes() {
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models/example-robot-data");
    assert!(meshes.is_dir(), "{} is missing", meshes.display());
    for example in ["examples/ur5_spatial.toml", "examples/kinova_spatial.toml"] {
        let text = std::fs::read_to_string(example).unwrap();
        let mut file = ScenarioFile::parse(&text, example).unwrap();
        file.chaser.mesh_path = Some(vec![meshes.clone()]);
        let s = file
            .build(Path::new("examples"), example)
            .unwrap()
            .into_scenario();
        let v = chaser_visuals(&file, Path::new("examples"), &s.chaser);
        let dae: Vec<_> = v
            .iter()
            .filter_map(|x| match &x.shape {
                Shape::Mesh { path, .. } if path.extension().is_some_and(|e| e == "dae") => {
                    Some((x, path))
                }
                _ => None,
            })
            .collect();
        assert!(dae.len() >= 6, "{example}: {} COLLADA visuals", dae.len());
        for (x, path) in &dae {
            assert!(x.note.is_none(), "{example}: {:?}", x.note);
            let bytes = std::fs::read(path).unwrap();
            let m = deorbit::visuals::collada_meshes(&bytes).unwrap();
            let triangles: usize = m.iter().map(|m| m.triangles.len()).sum();
            assert!(triangles > 100, "{}: {triangles} triangles", path.display());
        }
    }
    let extent = |name: &str| {
        let p = meshes.join(format!(
            "robots/ur_description/meshes/ur5/visual/{name}.dae"
        ));
        let m = deorbit::visuals::collada_meshes(&std::fs::read(p).unwrap()).unwrap();
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for v in m.iter().flat_map(|m| &m.positions) {
            for k in 0..3 {
                (lo[k], hi[k]) = (lo[k].min(v[k]), hi[k].max(v[k]));
            }
        }
        let e: Vec<f32> = (0..3).map(|k| hi[k] - lo[k]).collect();
        println!(
            "{name}: extents {e:?} m, colours {:?}",
            m.iter().map(|m| m.colour).collect::<Vec<_>>()
        );
        e.into_iter().fold(0.0, f32::max)
    };
    let upper = extent("upperarm");
    let fore = extent("forearm");
    assert!((0.425..0.6).contains(&upper), "upper arm {upper} m");
    assert!((0.392..0.55).contains(&fore), "forearm {fore} m");
}
