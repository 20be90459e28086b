//! The 3-D replay (`--features replay`): recordings read back with Rerun's own decoder agree
//! with the trace to f32 precision; a replay rebuilt from a run folder agrees with the live one;
//! bad inputs give clear errors and leave nothing behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use deorbit::kinematics::KinematicsWorkspace;
use deorbit::replay::read::{LoggedPose, Recording, read};
use deorbit::replay::{Recorder, ReplayObserver, ReplayOptions, Scene};
use deorbit::scenario::ScenarioFile;
use deorbit::sim::{RunModel, Scenario, Simulation, Step, Trace, TraceOptions};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn deorbit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_deorbit"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run deorbit")
}

/// `example`, shortened to `duration` seconds, traced every `dt` with the configuration.
fn short(example: &str, duration: f64, dt: f64) -> (ScenarioFile, Scenario) {
    let text = std::fs::read_to_string(example).unwrap();
    let file = ScenarioFile::parse(&text, example).unwrap();
    let mut s = file
        .build(Path::new("examples"), example)
        .unwrap()
        .into_scenario();
    s.duration = duration;
    s.trace = TraceOptions {
        interval: Some(dt),
        configuration: true,
    };
    (file, s)
}

/// Runs `s` with a live replay at `path` (`rate` frames per second); the trace in memory.
fn run_with_replay(file: &ScenarioFile, s: &Scenario, path: &Path, rate: f64) -> Trace {
    let model = RunModel::compile(s.clone()).unwrap();
    let scene = Scene::new(file, Path::new("examples"), &model).unwrap();
    let mut rec = Recorder::create(path, scene).unwrap();
    let options = ReplayOptions {
        mesh_path: Vec::new(),
        frame_rate: rate,
        ..ReplayOptions::new(path.to_path_buf())
    };
    let interval = options.interval(s.duration).unwrap();
    let mut trace = Trace::default();
    {
        let mut sim = Simulation::new(s).unwrap();
        sim.set_trace_sink(s.trace.interval.unwrap(), Box::new(&mut trace))
            .unwrap();
        sim.add_observer(Box::new(ReplayObserver::new(
            &mut rec, interval, s.duration,
        )));
        while let Step::Accepted(_) = sim.step().unwrap() {}
    }
    rec.finish().unwrap();
    trace
}

fn col(trace: &Trace, name: &str) -> Vec<f64> {
    trace
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// Within f32 rounding of `want` (two units in the last place, with a floor for values near 0).
fn f32_close(got: f32, want: f64) -> bool {
    (got as f64 - want).abs() <= 2.0 * f32::EPSILON as f64 * want.abs().max(1e-3)
}

/// The end-effector's logged poses against the trace: position relative to the target from the
/// trace's columns, attitude from forward kinematics at the trace's configuration.
fn check_ee_against_trace(s: &Scenario, trace: &Trace, poses: &[LoggedPose]) -> usize {
    let t = col(trace, "t");
    let ee: Vec<Vec<f64>> = ["ee_x", "ee_y", "ee_z"]
        .iter()
        .map(|c| col(trace, c))
        .collect();
    let tg: Vec<Vec<f64>> = ["target_x", "target_y", "target_z"]
        .iter()
        .map(|c| col(trace, c))
        .collect();
    let nq = s.chaser.nq();
    let q: Vec<Vec<f64>> = (1..=nq).map(|i| col(trace, &format!("q_{i}"))).collect();
    let mut kin = KinematicsWorkspace::new(&s.chaser);
    let mut compared = 0;
    for p in poses {
        let Some(i) = t.iter().position(|&x| (x - p.t).abs() < 1e-9) else {
            continue;
        };
        for k in 0..3 {
            let want = ee[k][i] - tg[k][i];
            assert!(
                f32_close(p.translation[k], want),
                "t = {}: ee[{k}] logged {} trace {want}",
                p.t,
                p.translation[k]
            );
        }
        let qi: Vec<f64> = q.iter().map(|c| c[i]).collect();
        kin.update_configuration(&s.chaser, &qi);
        let want = kin.ee_pose(&s.ee).rotation;
        let [x, y, z, w] = p.quaternion;
        let got = UnitQuaternion::from_quaternion(Quaternion::new(
            w as f64, x as f64, y as f64, z as f64,
        ));
        assert!(
            got.angle_to(&want) < 1e-6,
            "t = {}: attitude off by {}",
            p.t,
            got.angle_to(&want)
        );
        compared += 1;
    }
    compared
}

#[test]
fn a_spatial_recording_reads_back_as_the_trace() {
    let dir = scratch("replay_spatial");
    let path = dir.join("ur5.rrd");
    let (file, s) = short("examples/ur5_spatial.toml", 2.0, 0.05);
    let trace = run_with_replay(&file, &s, &path, 20.0);
    let r: Recording = read(&path).unwrap();
    // Every body, the target and its parts, the contact and base arrows, the plots.
    for b in s.chaser.bodies() {
        let e = format!("world/chaser/{}", b.name);
        assert_eq!(r.frames(&e), trace.rows(), "{e}");
    }
    for e in [
        "world",
        "world/target",
        "world/target/body",
        "world/target/contact_frame",
        "world/target/plan",
        "world/chaser/ee",
        "world/spring",
        "world/contact_force",
        "world/base_force",
        "world/base_torque",
        "world/target/ee_path",
        "world/target/contact_frame/face",
        "plots/contact_error",
        "plots/force",
        "plots/joint_torques",
        "plots/base_force",
        "plots/base_torque",
        "plots/tracking_error",
        "plots/w_condition",
    ] {
        assert!(r.entities.contains(e), "{e} missing from {:?}", r.entities);
    }
    // 20 frames per second over 2 s: 41 frames, on the trace's rows.
    assert_eq!(r.frames("world/target"), 41);
    assert_eq!(trace.rows(), 41);
    let ee = &r.poses["world/chaser/ee"];
    assert_eq!(check_ee_against_trace(&s, &trace, ee), 41);
    // The plots are the trace's columns (stored as f64: the same numbers).
    let same = |entity: &str, columns: &[String], scale: f64| {
        let want: Vec<Vec<f64>> = columns.iter().map(|c| col(&trace, c)).collect();
        let got = &r.scalars[entity];
        assert_eq!(got.len(), trace.rows(), "{entity}");
        for (k, (t, v)) in got.iter().enumerate() {
            assert!((t - 0.05 * k as f64).abs() < 1e-9, "{entity}: t = {t}");
            assert_eq!(v.len(), columns.len(), "{entity}");
            for (j, x) in v.iter().enumerate() {
                let w = want[j][k] * scale;
                assert!(
                    (x - w).abs() <= 1e-12 * (1.0 + w.abs()),
                    "{entity}[{j}] at {t}: {x} vs {w}"
                );
            }
        }
    };
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    same("plots/contact_error", &names(&["contact_error"]), 1e6);
    same("plots/force", &names(&["f_ext", "f_des"]), 1.0);
    let tau: Vec<String> = (1..=6).map(|i| format!("tau_{i}")).collect();
    same("plots/joint_torques", &tau, 1.0);
    same(
        "plots/base_force",
        &names(&["base_force_x", "base_force_y", "base_force_z"]),
        1.0,
    );
    same("plots/w_condition", &names(&["w_condition"]), 1.0);
    // The layout written with it is not in the recording's data.
    assert!(!r.entities.iter().any(|e| e.starts_with("view/")));
}

#[test]
fn a_moving_target_is_logged_turning_and_the_view_follows_it() {
    let dir = scratch("replay_moving");
    let path = dir.join("moving.rrd");
    let (file, s) = short("examples/moving_target.toml", 3.0, 0.1);
    let trace = run_with_replay(&file, &s, &path, 10.0);
    let r = read(&path).unwrap();
    let target = &r.poses["world/target"];
    assert_eq!(target.len(), trace.rows());
    // The target's attitude is the trace's; its position is the view's origin.
    let qw = col(&trace, "target_qw");
    let qx = col(&trace, "target_qx");
    for (k, p) in target.iter().enumerate() {
        assert_eq!(p.translation, [0.0; 3]);
        assert!(f32_close(p.quaternion[3], qw[k]) || f32_close(-p.quaternion[3], qw[k]));
        assert!(f32_close(p.quaternion[0], qx[k]) || f32_close(-p.quaternion[0], qx[k]));
    }
    let first = target.first().unwrap().quaternion;
    let last = target.last().unwrap().quaternion;
    assert_ne!(
        first, last,
        "the target does not turn in moving_target.toml"
    );
    assert!(check_ee_against_trace(&s, &trace, &r.poses["world/chaser/ee"]) == trace.rows());
}

#[test]
fn a_replay_rebuilt_from_the_run_folder_equals_the_live_one() {
    let dir = scratch("replay_rebuild");
    let scenario = dir.join("s.toml");
    let text = std::fs::read_to_string("examples/ur5_spatial.toml").unwrap();
    let text = text
        .replace("duration = 45.0", "duration = 1.5")
        .replace(
            "trace_interval = 0.01",
            "trace_interval = 0.05\ntrace_configuration = true",
        )
        .replace(
            "urdf = \"../models/",
            &format!("urdf = \"{}/models/", env!("CARGO_MANIFEST_DIR")),
        );
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("run");
    let o = deorbit(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--replay-rate",
        "20",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("replay.rrd"), "{stdout}");
    let live = read(&out.join("replay.rrd")).unwrap();
    let rebuilt_path = dir.join("rebuilt.rrd");
    let o = deorbit(&[
        "replay",
        out.to_str().unwrap(),
        "--out",
        rebuilt_path.to_str().unwrap(),
        "--replay-rate",
        "20",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rebuilt = read(&rebuilt_path).unwrap();
    assert_eq!(live.frames("world/chaser/ee"), 31);
    for (entity, a) in &live.poses {
        let b = &rebuilt.poses[entity];
        assert_eq!(a.len(), b.len(), "{entity}");
        for (x, y) in a.iter().zip(b) {
            assert!((x.t - y.t).abs() < 1e-9, "{entity}");
            for k in 0..3 {
                // The trace's CSV holds each value to 17 significant digits: f32 agrees.
                assert!(
                    f32_close(y.translation[k], x.translation[k] as f64),
                    "{entity} at {}",
                    x.t
                );
            }
        }
    }
    // Onset markers: the live one at the event, the rebuilt one at the first row in contact.
    let onsets = |r: &Recording| {
        r.entities
            .iter()
            .filter(|e| e.contains("events/onset"))
            .count()
    };
    assert_eq!(onsets(&live), onsets(&rebuilt));
    // The default output goes into the folder and its manifest.
    let o = deorbit(&["replay", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(manifest.contains("replay.rrd"));
    let o = deorbit(&[
        "replay",
        out.to_str().unwrap(),
        "--check",
        out.join("replay.rrd").to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("31 frames"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn a_trace_without_configuration_is_refused_by_name() {
    let dir = scratch("replay_noconfig");
    let out = dir.join("run");
    let o = deorbit(&["simulate", "--out", out.to_str().unwrap(), "--no-replay"]);
    assert!(o.status.success());
    assert!(!out.join("replay.rrd").exists());
    let o = deorbit(&["replay", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("traces.csv") && err.contains("trace_configuration"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    assert!(!out.join("replay.rrd").exists());
    let o = deorbit(&["replay", dir.join("nowhere").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("scenario.toml"),
        "{err}"
    );
}

#[test]
fn an_unwritable_replay_path_fails_before_the_run_and_leaves_nothing() {
    let dir = scratch("replay_unwritable");
    let out = dir.join("run");
    let bad = dir.join("no/such/folder/x.rrd");
    let o = deorbit(&[
        "simulate",
        "--out",
        out.to_str().unwrap(),
        &format!("--replay={}", bad.display()),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("x.rrd"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!err.contains("panicked"));
    assert!(!out.join("summary.json").exists());
    // A folder in the way.
    let o = deorbit(&[
        "simulate",
        "--out",
        out.to_str().unwrap(),
        &format!("--replay={}", dir.display()),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("is a folder"), "{err}");
    // Nothing half-written beside the path.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert!(
        left.iter().all(|n| !n.to_string_lossy().contains(".tmp-")),
        "{left:?}"
    );
}

#[test]
fn a_mesh_that_is_found_is_logged_as_an_asset_and_one_that_is_not_falls_back() {
    let dir = scratch("replay_mesh");
    // A one-triangle OBJ beside a two-link URDF that names it and a missing one.
    std::fs::write(
        dir.join("tri.obj"),
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n",
    )
    .unwrap();
    let urdf = r#"<robot name="two">
  <link name="root"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="tri.obj" scale="2 2 2"/></geometry></visual></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://two/meshes/missing.stl"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="root"/><child link="a"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit effort="10" velocity="1" lower="-3" upper="3"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit effort="10" velocity="1" lower="-3" upper="3"/></joint>
</robot>"#;
    std::fs::write(dir.join("two.urdf"), urdf).unwrap();
    let text = std::fs::read_to_string("examples/paper_planar.toml").unwrap();
    let file = ScenarioFile::parse(&text, "paper_planar.toml").unwrap();
    let s = file
        .build(Path::new("examples"), "paper_planar.toml")
        .unwrap();
    // The URDF's visuals on a model of its own (the replay draws the model's bodies).
    let model = deorbit::kinematics::ChaserModel::from_urdf_file(
        dir.join("two.urdf"),
        deorbit::kinematics::RootJoint::Fixed,
    )
    .unwrap();
    let mut mfile = file.clone();
    mfile.chaser.model = None;
    mfile.chaser.urdf = Some(dir.join("two.urdf"));
    let v = deorbit::visuals::chaser_visuals(&mfile, &dir, &model);
    assert!(v.iter().any(|x| matches!(&x.shape, deorbit::visuals::Shape::Mesh { path, scale } if path.ends_with("tri.obj") && *scale == [2.0; 3])));
    let missing = v.iter().find(|x| x.link == "b").unwrap();
    assert!(
        missing.note.as_deref().unwrap().contains("not found"),
        "{:?}",
        missing.note
    );
    // The planar example's scene with these visuals recorded: the mesh is an asset entity.
    let mut scene = Scene::new(&file, Path::new("examples"), &s).unwrap();
    let mut mesh = v.iter().find(|x| x.link == "a").unwrap().clone();
    mesh.body = 1;
    scene.visuals.push(mesh);
    let path = dir.join("mesh.rrd");
    let rec = Recorder::create(&path, scene).unwrap();
    rec.finish().unwrap();
    let r = read(&path).unwrap();
    let n = s.scenario().chaser.bodies()[1].name.clone();
    let k = Scene::new(&file, Path::new("examples"), &s)
        .unwrap()
        .visuals
        .len();
    assert!(
        r.entities.contains(&format!("world/chaser/{n}/visual_{k}")),
        "{:?}",
        r.entities
    );
    // The same mesh gone by the time of recording: an error naming it, no file left.
    std::fs::remove_file(dir.join("tri.obj")).unwrap();
    let mut scene = Scene::new(&file, Path::new("examples"), &s).unwrap();
    let mut mesh = v.iter().find(|x| x.link == "a").unwrap().clone();
    mesh.body = 1;
    scene.visuals.push(mesh);
    let err = Recorder::create(&dir.join("gone.rrd"), scene)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("tri.obj"), "{err}");
    assert!(!dir.join("gone.rrd").exists());
}

#[test]
fn in_orbit_the_view_is_the_targets_lvlh_frame() {
    let dir = scratch("replay_orbit");
    let path = dir.join("leo.rrd");
    // The target is held in LVLH: in the view's LVLH axes it must not turn, while in world axes
    // (inertial) it turns at the orbit rate, n = 1.0e-3 rad/s at 800 km: 0.06 rad in 60 s.
    let (file, s) = short("examples/leo_deorbit.toml", 60.0, 1.0);
    let trace = run_with_replay(&file, &s, &path, 1.0);
    let r = read(&path).unwrap();
    let poses = &r.poses["world/target"];
    assert_eq!(poses.len(), trace.rows());
    let q = |p: &LoggedPose| {
        let [x, y, z, w] = p.quaternion;
        UnitQuaternion::from_quaternion(Quaternion::new(w as f64, x as f64, y as f64, z as f64))
    };
    let first = q(&poses[0]);
    let worst = poses
        .iter()
        .map(|p| q(p).angle_to(&first))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-5,
        "the LVLH-held target turns by {worst} rad in the LVLH view"
    );
    // In world axes it turned with the orbit.
    let att = |k: usize| {
        let c = |n: &str| col(&trace, n)[k];
        UnitQuaternion::from_quaternion(Quaternion::new(
            c("target_qw"),
            c("target_qx"),
            c("target_qy"),
            c("target_qz"),
        ))
    };
    let turned = att(trace.rows() - 1).angle_to(&att(0));
    assert!(
        (turned - 0.06).abs() < 0.005,
        "turned {turned} rad in world axes"
    );
    // The end-effector's logged position is the trace's, turned into LVLH by the trace's own
    // rotation columns.
    let ee = &r.poses["world/chaser/ee"];
    for (k, p) in ee.iter().enumerate() {
        let c = |n: &str| col(&trace, n)[k];
        let l = UnitQuaternion::from_quaternion(Quaternion::new(
            c("lvlh_qw"),
            c("lvlh_qx"),
            c("lvlh_qy"),
            c("lvlh_qz"),
        ));
        let rel = Vector3::new(
            c("ee_x") - c("target_x"),
            c("ee_y") - c("target_y"),
            c("ee_z") - c("target_z"),
        );
        let want = l * rel;
        for i in 0..3 {
            assert!(
                f32_close(p.translation[i], want[i]),
                "t = {}: {} vs {}",
                p.t,
                p.translation[i],
                want[i]
            );
        }
    }
}

/// With friction the replay draws the friction force at the pad, the pad's stick state and a
/// plot of `|f_t|` against `mu F_n`, the trace's friction columns.
#[test]
fn a_friction_recording_has_its_force_pad_and_plot() {
    let dir = scratch("replay_friction");
    let path = dir.join("stuck.rrd");
    let (file, s) = short("examples/ur5_friction_stuck.toml", 31.0, 0.05);
    let trace = run_with_replay(&file, &s, &path, 20.0);
    let r: Recording = read(&path).unwrap();
    for e in ["world/friction_force", "world/pad", "plots/friction"] {
        assert!(r.entities.contains(e), "{e} missing from {:?}", r.entities);
    }
    let (t1, t2, limit) = (
        col(&trace, "friction_t1"),
        col(&trace, "friction_t2"),
        col(&trace, "friction_limit"),
    );
    let got = &r.scalars["plots/friction"];
    assert_eq!(got.len(), trace.rows());
    let mut loaded = 0;
    for (k, (_, v)) in got.iter().enumerate() {
        let want = [(t1[k] * t1[k] + t2[k] * t2[k]).sqrt(), limit[k]];
        for j in 0..2 {
            assert!(
                (v[j] - want[j]).abs() <= 1e-12 * (1.0 + want[j].abs()),
                "plots/friction[{j}] at row {k}: {} vs {}",
                v[j],
                want[j]
            );
        }
        loaded += usize::from(v[0] > 0.0);
    }
    assert!(loaded > 10, "the friction carries load after the touchdown");
}

/// With `--mesh-path` at the example-robot-data meshes (beside the clone), the UR5's links are
/// recorded as its COLLADA triangle meshes, each below its visual's entity; the Kinova's too; a
/// scenario's own `chaser.mesh_path` does the same.
/// Without it they are the stand-ins.
#[test]
fn the_arms_are_recorded_with_their_collada_meshes() {
    let meshes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models/example-robot-data");
    let meshes = meshes.to_str().unwrap().to_string();
    let dir = scratch("replay_collada");
    let mesh_entities = |rrd: &Path| {
        let r = read(rrd).unwrap();
        r.entities.iter().filter(|e| e.contains("/mesh_")).count()
    };
    for (example, links) in [("ur5_spatial", 6), ("kinova_spatial", 6)] {
        let out = dir.join(example);
        let scenario = format!("examples/{example}.toml");
        let args = [
            "simulate",
            &scenario,
            "--out",
            out.to_str().unwrap(),
            "--mesh-path",
            &meshes,
        ];
        let o = deorbit(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let n = mesh_entities(&out.join("replay.rrd"));
        assert!(n >= links, "{example}: {n} mesh entities");
        let plain = dir.join(format!("{example}_plain"));
        let o = deorbit(&["simulate", &scenario, "--out", plain.to_str().unwrap()]);
        assert!(o.status.success());
        assert_eq!(mesh_entities(&plain.join("replay.rrd")), 0);
    }
    // The scenario's own key, relative to the scenario file.
    let text = std::fs::read_to_string("examples/ur5_spatial.toml")
        .unwrap()
        .replace("duration = 45.0", "duration = 1.0")
        .replace(
            "ee_link = \"tool0\"",
            &format!("ee_link = \"tool0\"\nmesh_path = [{meshes:?}]"),
        )
        .replace(
            "urdf = \"../models/",
            &format!("urdf = \"{}/models/", env!("CARGO_MANIFEST_DIR")),
        );
    let scenario = dir.join("keyed.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("keyed");
    let o = deorbit(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(mesh_entities(&out.join("replay.rrd")) >= 6);
}
