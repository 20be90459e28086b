//! The contract documents cannot drift from the code: every `summary.json` field has the row its
//! declaration writes (`deorbit_sim::documented_fields`), every trace column and every scenario
//! key has its entry in `docs/`.

use std::path::Path;

use deorbit::output::summary_json;
use deorbit::sim::{TraceSchema, simulate};

fn doc(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("docs")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn documented(text: &str, key: &str) -> bool {
    text.contains(&format!("`{key}`"))
}

/// The docs' row of a field, as its declaration writes it.
fn row(key: &str, unit: &str, meaning: &str) -> String {
    format!("| `{key}` | {unit} | {meaning} |")
}

/// Each field's row is in `text`, in the fields' order.
fn assert_rows_in_order<'a>(text: &str, fields: impl Iterator<Item = (&'a str, &'a str, &'a str)>) {
    let mut at = None;
    for (key, unit, meaning) in fields {
        let want = row(key, unit, meaning);
        let found = text
            .find(&want)
            .unwrap_or_else(|| panic!("docs/outputs.md lacks the row {want}"));
        assert!(
            at.is_none_or(|a| found > a),
            "docs/outputs.md: the row of `{key}` is out of file order"
        );
        at = Some(found);
    }
}

#[test]
fn every_summary_field_is_documented_as_declared_in_file_order() {
    let text = doc("outputs.md");
    assert_rows_in_order(&text, deorbit::sim::documented_fields());
    for (key, unit, meaning) in deorbit::sim::documented_design_bounds() {
        let want = row(key, unit, meaning);
        assert!(text.contains(&want), "docs/outputs.md lacks the row {want}");
    }
}

#[test]
fn a_summary_has_the_declared_keys_in_their_order() {
    let mut s = deorbit::scenario::paper_planar().unwrap().into_scenario();
    s.trace.interval = None;
    s.duration = 101.0;
    let v = summary_json(&simulate(&s, |_| {}).unwrap().summary);
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    let declared: Vec<&str> = deorbit::sim::documented_fields()
        .map(|f| f.0)
        .filter(|k| !["orbit", "friction"].contains(k))
        .collect();
    assert_eq!(keys, declared);
}

#[test]
fn every_orbit_field_is_documented_as_declared_in_file_order() {
    let text = doc("outputs.md");
    let section = &text[text
        .find("The `orbit` object (runs with")
        .expect("the orbit section")..];
    assert_rows_in_order(section, deorbit::sim::documented_orbit_fields());
}

#[test]
fn an_orbit_object_has_the_declared_keys_in_their_order() {
    let mut s = deorbit::scenario::load(Path::new("examples/leo_deorbit.toml"))
        .unwrap()
        .into_scenario();
    s.trace.interval = None;
    s.duration = 40.0;
    let v = summary_json(&simulate(&s, |_| {}).unwrap().summary);
    let keys: Vec<&str> = v["orbit"]
        .as_object()
        .expect("an orbit object")
        .keys()
        .map(String::as_str)
        .collect();
    let declared: Vec<&str> = deorbit::sim::documented_orbit_fields()
        .map(|f| f.0)
        .collect();
    assert_eq!(keys, declared);
}

#[test]
fn every_friction_field_is_documented_as_declared_in_file_order() {
    let text = doc("outputs.md");
    let section = &text[text
        .find("The `friction` object (runs with")
        .expect("the friction section")..];
    assert_rows_in_order(section, deorbit::sim::documented_friction_fields());
}

#[test]
fn a_friction_object_has_the_declared_keys_and_a_frictionless_run_none() {
    let mut s = deorbit::sim::PlanarCase::paper().scenario().unwrap();
    s.trace.interval = None;
    s.duration = 1.0;
    let v = summary_json(&simulate(&s, |_| {}).unwrap().summary);
    assert!(
        v.get("friction").is_none(),
        "a frictionless run has no friction object"
    );
    s.contact.friction = Some(deorbit::contact::Friction {
        mu_s: 0.5,
        mu_k: 0.4,
        stiffness: 1e4,
        damping: 1e3,
    });
    let v = summary_json(&simulate(&s, |_| {}).unwrap().summary);
    let keys: Vec<&str> = v["friction"]
        .as_object()
        .expect("a friction object")
        .keys()
        .map(String::as_str)
        .collect();
    let declared: Vec<&str> = deorbit::sim::documented_friction_fields()
        .map(|f| f.0)
        .collect();
    assert_eq!(keys, declared);
}

#[test]
fn every_trace_column_is_documented_with_its_unit() {
    let text = doc("outputs.md");
    for c in TraceSchema::documented() {
        let row = text
            .lines()
            .find(|l| l.starts_with(&format!("| `{}` |", c.name)))
            .unwrap_or_else(|| panic!("docs/outputs.md has no row for trace column {}", c.name));
        assert!(
            row.contains(c.unit),
            "{}: unit {} not in '{row}'",
            c.name,
            c.unit
        );
    }
}

/// `table.key` paths of a TOML document (arrays are leaves).
fn key_paths(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    if let toml::Value::Table(t) = v {
        for (k, x) in t {
            let p = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if x.is_table() {
                key_paths(&p, x, out);
            } else {
                out.push(p);
            }
        }
    }
}

/// Every key the examples use, and the optional ones they do not, is a documented key path.
#[test]
fn every_scenario_key_is_documented() {
    let text = doc("scenario.md");
    let paths = every_key_path();
    let missing: Vec<&String> = paths.iter().filter(|p| !documented(&text, p)).collect();
    assert!(missing.is_empty(), "docs/scenario.md lacks {missing:?}");
}

/// The keys no example uses; the parser accepts each (unknown keys are errors).
const EXTRA_KEYS: &str = r#"
name = "every key"
[chaser]
root = "free"
ee_link = "tool0"
[chaser.base]
mass = 500.0
com = [0.0, 0.0, 0.0]
inertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
[chaser.arm]
urdf = "../models/example-robot-data/ur5.urdf"
mount = { xyz = [0.0, 0.0, 0.0], rpy_deg = [0.0, 0.0, 0.0] }
[chaser.initial]
q = [0.0]
u = [0.0]
[target]
mass = 1.0
inertia_diag = [1.0, 1.0, 1.0]
position = [1.0, 0.0, 0.0]
attitude = "pd"
attitude_kp = 1.0
attitude_kd = 1.0
[contact]
l0 = 0.1
k_e = 1.0
hunt_crossley = 0.0
k_t = 1.0
c_t = 1.0
[design]
zeta_f = 1.0
omega_nf = 1.0
k_d = 1.0
f_d = 1.0
a = 1e-6
a2 = 1e-6
blend_derivatives = "frozen"
[trajectory]
duration = 1.0
order = "cubic"
impact_velocity = 1e-6
contact_roll_deg = 0.0
[controller]
target_mass_estimate = 1.0
target_inertia_scale = 1.0
target_attitude_model = "free"
mass_scale = 1.0
inertia_scale = 1.0
joint_torque_limit = 1.0
base_force_limit = 1.0
base_torque_limit = 1.0
noise = { force = 0.0, attitude = 0.0, angular_velocity = 0.0 }
force_deadband = 0.0
posture = { joint_reference = [0.0], joint_stiffness = 1.0, joint_damping = 1.0, base_velocity_damping = 1.0, base_angular_damping = 1.0 }
[simulation]
duration = 1.0
integrator = "rk4"
dt = 1e-3
rtol = 1e-8
atol = 1e-9
max_step = 0.5
step_tolerance = 5e-5
max_steps = 1000000
max_trace_rows = 1000000
recentre_distance = 1e5
[orbit]
altitude = 800e3
target_drag_area = 1.0
recentre_distance = 1000.0
entry_altitude = 100e3
"#;

/// The key table (`deorbit::scenario::key`) names every setting the engine reports by a key of
/// the file format (a value's path, or a table's), and each is documented.
#[test]
fn every_setting_has_a_documented_key() {
    let text = doc("scenario.md");
    let paths = every_key_path();
    for setting in deorbit::sim::Setting::ALL {
        if let deorbit::sim::Setting::IntegratorSetting(_) = setting {
            // A caller's own integrator: `simulation.` and the name it gives.
            continue;
        }
        let key = deorbit::scenario::key(setting);
        let table = format!("{key}.");
        assert!(
            paths.iter().any(|p| *p == key || p.starts_with(&table)),
            "{setting:?}: {key} is no key of the scenario file"
        );
        // A table's setting (`contact`, `controller.noise`) is documented by its keys' rows.
        let in_table = |p: &String| p.starts_with(&table) && documented(&text, p);
        assert!(
            documented(&text, &key) || paths.iter().any(in_table),
            "{setting:?}: docs/scenario.md lacks {key}"
        );
    }
}

/// The key paths of every example, and of the optional keys no example uses.
fn every_key_path() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    for e in std::fs::read_dir(root.join("examples")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let v: toml::Value = toml::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            key_paths("", &v, &mut paths);
        }
    }
    let extra = EXTRA_KEYS;
    deorbit::scenario::ScenarioFile::parse(extra, "every key").unwrap();
    key_paths("", &toml::from_str(extra).unwrap(), &mut paths);
    paths.sort();
    paths.dedup();
    paths
}
