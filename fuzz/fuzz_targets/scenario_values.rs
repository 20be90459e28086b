//! Structure-aware: one of the example scenarios with up to four of its keys changed (a value
//! replaced by any float, integer, boolean, string or array, an array element changed, a key
//! removed), through the same parser and checks as `deorbit check`. Byte-level mutation of TOML
//! (the `scenario` target) mostly exercises the TOML parser; this one reaches every check.
//! Whatever `check` accepts must set up a run.
#![no_main]

use std::path::Path;

use deorbit::scenario::ScenarioFile;
use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use toml::{Table, Value};

const EXAMPLES: [&str; 10] = [
    include_str!("../../examples/paper_planar.toml"),
    include_str!("../../examples/sampled_control.toml"),
    include_str!("../../examples/sustained_push.toml"),
    include_str!("../../examples/ur5_spatial.toml"),
    include_str!("../../examples/ur5_sustained_push.toml"),
    include_str!("../../examples/kinova_spatial.toml"),
    include_str!("../../examples/arm7_spatial.toml"),
    include_str!("../../examples/moving_target.toml"),
    include_str!("../../examples/kinova300_heavy_oblique.toml"),
    include_str!("../../examples/paper_planar.toml"),
];

/// Every leaf key path of `t` (tables descended, arrays as leaves).
fn leaves(t: &Table, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        at.push(k.clone());
        match v {
            Value::Table(sub) => leaves(sub, at, out),
            _ => out.push(at.clone()),
        }
        at.pop();
    }
}

fn number(u: &mut Unstructured) -> Result<f64> {
    const SPECIAL: [f64; 12] = [
        0.0,
        -0.0,
        -1.0,
        1e-300,
        1e300,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e-12,
        1e12,
        f64::MIN_POSITIVE,
        f64::MAX,
    ];
    Ok(if u.arbitrary()? {
        SPECIAL[u.choose_index(SPECIAL.len())?]
    } else {
        f64::from_bits(u.arbitrary()?)
    })
}

fn value(u: &mut Unstructured) -> Result<Value> {
    Ok(match u.int_in_range(0..=5)? {
        0 => Value::Float(number(u)?),
        1 => Value::Integer(u.arbitrary()?),
        2 => Value::Boolean(u.arbitrary()?),
        3 => Value::String(u.arbitrary()?),
        4 => {
            let n = u.int_in_range(0..=7)?;
            Value::Array(
                (0..n)
                    .map(|_| number(u).map(Value::Float))
                    .collect::<Result<_>>()?,
            )
        }
        _ => Value::Table(Table::new()),
    })
}

fn edit(t: &mut Table, u: &mut Unstructured) -> Result<()> {
    let mut paths = Vec::new();
    leaves(t, &mut Vec::new(), &mut paths);
    if paths.is_empty() {
        return Ok(());
    }
    let path = &paths[u.choose_index(paths.len())?];
    let mut table = &mut *t;
    for k in &path[..path.len() - 1] {
        let Some(Value::Table(sub)) = table.get_mut(k) else {
            return Ok(());
        };
        table = sub;
    }
    let key = &path[path.len() - 1];
    match u.int_in_range(0..=3)? {
        0 => {
            table.remove(key);
        }
        1 => {
            if let Some(Value::Array(a)) = table.get_mut(key)
                && !a.is_empty()
            {
                let i = u.choose_index(a.len())?;
                a[i] = Value::Float(number(u)?);
            } else {
                table.insert(key.clone(), Value::Float(number(u)?));
            }
        }
        _ => {
            table.insert(key.clone(), value(u)?);
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok(i) = u.choose_index(EXAMPLES.len()) else {
        return;
    };
    let mut table: Table = toml::from_str(EXAMPLES[i]).expect("examples parse");
    let edits = u.int_in_range(1..=4).unwrap_or(1);
    for _ in 0..edits {
        if edit(&mut table, &mut u).is_err() {
            break;
        }
    }
    let Ok(text) = toml::to_string(&table) else {
        return;
    };
    let Ok(file) = ScenarioFile::parse(&text, "fuzz.toml") else {
        return;
    };
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let Ok(scenario) = file.build(&examples, "fuzz.toml") else {
        return;
    };
    if let Err(e) = deorbit::sim::Simulation::new(&scenario) {
        panic!("check accepted the scenario but the run's set-up failed: {e}\n{text}");
    }
});
