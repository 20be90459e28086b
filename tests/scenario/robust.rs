//! Robust design (`docs/robust.md`): the search exact where the closed forms are, the runs
//! agreeing with them, a contradictory set refused by its requirement, set errors by key.

use std::path::Path;

use deorbit::robust::{
    Requirement, RobustError, RobustSet, certify, closed_form, evaluate_closed_form, search,
};

fn set(body: &str) -> Result<RobustSet, RobustError> {
    let text = format!("scenario = \"paper_planar.toml\"\n{body}");
    RobustSet::parse(&text, "set.toml", Path::new("examples"))
}

/// `A_c / A_c,min` of eqs. (52) and (56) for the paper's gains against a wrist of stiffness
/// `k_e`, derived here: with `c = m_d zeta_c omega_nc = b_d / 2` (independent of k_e),
/// `rho^2 = ((m_d omega_nc v)^2 - 2 F c v + F^2) / (F^2 (1 - zeta_c^2))`.
fn rho_terms(k_e: f64) -> (f64, f64) {
    let (zeta_f, omega_nf, k_d) = (1.0, 0.6, 100.0);
    let m_d = k_d / (omega_nf * omega_nf);
    let omega_nc = omega_nf * ((k_d + k_e) / k_d).sqrt();
    let zeta_c = zeta_f * (k_d / (k_d + k_e)).sqrt();
    (m_d * omega_nc, 1.0 - zeta_c * zeta_c)
}

/// With only k_e uncertain and the planned impact velocity free, the search's velocity is the
/// one at which the oscillation is as large relative to its least at both ends of the range,
/// the root of a quadratic, and its worst `A_c,min / A_c` is that ratio's inverse, to 1e-9.
#[test]
fn with_only_the_stiffness_uncertain_the_search_is_the_closed_form() {
    let s = set(
        "[uncertain]\n\"contact.k_e\" = { range = [8000.0, 12000.0] }\n\
                 [design]\nimpact_velocity = [1e-7, 1e-4]\n[search]\nobjective = \"amplitude\"\n",
    )
    .unwrap();
    let report = search(&s, &|_| {}).unwrap();
    let (f, c) = (0.1, 0.5 * 2.0 * 1.0 * 0.6 * (100.0 / 0.36));
    let ((w1, d1), (w2, d2)) = (rho_terms(8000.0), rho_terms(12000.0));
    // (w1^2 v^2 - 2 f c v + f^2) / d1 = (w2^2 v^2 - 2 f c v + f^2) / d2
    let a = w1 * w1 / d1 - w2 * w2 / d2;
    let b = -2.0 * f * c * (1.0 / d1 - 1.0 / d2);
    let cc = f * f * (1.0 / d1 - 1.0 / d2);
    let roots = [
        (-b + (b * b - 4.0 * a * cc).sqrt()) / (2.0 * a),
        (-b - (b * b - 4.0 * a * cc).sqrt()) / (2.0 * a),
    ];
    // The root between v_d(12 kN/m) and v_d(8 kN/m).
    let v_d = |k_e: f64| f * c / ((rho_terms(k_e).0).powi(2));
    let v = roots
        .into_iter()
        .find(|v| (v_d(12000.0)..=v_d(8000.0)).contains(v))
        .expect("a root between the two v_d");
    let rho = ((w1 * w1 * v * v - 2.0 * f * c * v + f * f) / (f * f * d1)).sqrt();
    let found = report.design.impact_velocity;
    assert!((found - v).abs() <= 1e-9 * v, "{found:e} against {v:e}");
    let worst = report.evaluation.amplitude;
    assert!(
        (worst - 1.0 / rho).abs() <= 1e-9,
        "{worst} against {}",
        1.0 / rho
    );
    // The recipe's v_d (at the nominal 10 kN/m) is worse at one end.
    let nominal = evaluate_closed_form(&s, &s.nominal_design());
    assert!(nominal.amplitude < worst);
    assert!(!report.simulated && report.runs == 0);
}

/// The runs at the set's corners agree with the closed forms they are run at (the contact
/// error's first minimum over e_ss) within the integration's error.
#[test]
fn runs_at_the_corners_agree_with_the_closed_forms() {
    let s = set("[uncertain]\n\"contact.k_e\" = { scale = [0.8, 1.2] }\n\
                 impact_velocity = { ratio = [0.5, 3.0] }\n")
    .unwrap();
    let d = s.nominal_design();
    let c = certify(&s, &d, "nominal", (Some(0), None), &|_, _| {}).unwrap();
    assert_eq!((c.corners, c.runs.len()), (4, 4));
    assert!(!c.certified);
    for run in &c.runs {
        let (k_u, v_u) = (run.point[0].unwrap(), run.point[1].unwrap());
        let k_e = 1e4 * (0.8 + 0.4 * k_u);
        let v0 = d.impact_velocity * (0.5 + 2.5 * v_u);
        let o = closed_form(&d, k_e, v0, 100.0, 0.05).unwrap();
        let simulated = run
            .margins
            .iter()
            .find(|m| m.0 == Requirement::ContactKept)
            .unwrap()
            .2;
        assert!(
            (simulated - o.e_min / o.e_ss).abs() < 1e-3,
            "k_e {k_e}, v0 {v0:e}: run {simulated}, closed form {}",
            o.e_min / o.e_ss
        );
    }
}

/// A settling time no design within the bounds can meet is refused with that requirement named,
/// after a bounded search.
#[test]
fn a_contradictory_set_is_refused_by_its_binding_requirement() {
    let s = set("[uncertain]\n\"contact.k_e\" = { scale = [0.8, 1.2] }\n\
                 [design]\nzeta_f = [0.5, 2.0]\nomega_nf = [0.3, 1.0]\n\
                 [requirements]\nsettling_time = 0.01\n")
    .unwrap();
    match search(&s, &|_| {}) {
        Err(RobustError::Infeasible { requirement, .. }) => {
            assert_eq!(requirement, "settling_time")
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

/// A set's errors name the file and the key.
#[test]
fn set_errors_name_the_key() {
    let cases = [
        (
            "[uncertain]\n\"contact.k_e\" = { rnage = [1.0, 2.0] }\n",
            "uncertain.\"contact.k_e\"",
        ),
        (
            "[uncertain]\n\"contact.k_e\" = { range = [2.0, 1.0] }\n",
            "uncertain.\"contact.k_e\"",
        ),
        (
            "[uncertain]\n\"controller.target_mass_estimate\" = { scale = [0.5, 2.0] }\n",
            "uncertain.\"controller.target_mass_estimate\"",
        ),
        (
            "[uncertain]\n\"contact.k_e\" = { range = [-5.0, 1.0] }\n",
            "uncertain.\"contact.k_e\"",
        ),
        (
            "[requirements]\ncontact_by = 50.0\n",
            "requirements.contact_by",
        ),
        ("[design]\nk_d = [0.0, 10.0]\n", "design.k_d"),
        ("[search]\nobjective = \"best\"\n", "search.objective"),
    ];
    for (body, key) in cases {
        let e = set(body).unwrap_err().to_string();
        assert!(
            e.starts_with("set.toml: ") && e.contains(key),
            "{body}: {e}"
        );
    }
}

/// The example's search (examples/robust/ur5_uncertain.toml): the scenario's own design misses a
/// requirement at a corner of the set, and the design the search chooses, run at its binding
/// point and at that corner, meets every requirement.
#[test]
fn the_examples_robust_design_meets_every_requirement_where_the_nominal_one_does_not() {
    let s = RobustSet::load(Path::new("examples/robust/ur5_uncertain.toml")).unwrap();
    let report = search(&s, &|_| {}).unwrap();
    assert!(report.simulated && report.exhausted.is_none());
    let nominal = report.nominal.binding();
    assert!(nominal.margin < 0.0, "{nominal:?}");
    let d = report.design;
    for point in [&report.evaluation.binding().at, &nominal.at] {
        let o = s.run_at(&d, point, None).unwrap();
        for (req, margin, value) in deorbit::robust::margins(&o, &s.requirements) {
            assert!(
                margin >= 0.0,
                "{req:?}: margin {margin} (value {value}) at {point:?}"
            );
        }
    }
    let o = s.run_at(&s.nominal_design(), &nominal.at, None).unwrap();
    let worst = deorbit::robust::margins(&o, &s.requirements)
        .into_iter()
        .map(|m| m.1)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(worst, nominal.margin);
}

/// A certificate is reproducible from its seed: the same points and the same margins, bit for
/// bit; another seed draws other points.
#[test]
fn a_certificate_is_reproducible_from_its_seed() {
    let body = "[uncertain]\n\"contact.k_e\" = { scale = [0.8, 1.2] }\n\
                impact_velocity = { ratio = [0.5, 2.0] }\n";
    let s = set(body).unwrap();
    let d = s.nominal_design();
    let margins = |s: &RobustSet| {
        let c = certify(s, &d, "x", (Some(3), None), &|_, _| {}).unwrap();
        c.runs
            .iter()
            .map(|r| (r.point.clone(), r.margins.clone()))
            .collect::<Vec<_>>()
    };
    let first = margins(&s);
    assert_eq!(first.len(), 4 + 3);
    assert_eq!(format!("{first:?}"), format!("{:?}", margins(&s)));
    let other = set(&format!("{body}[certificate]\nseed = 2\n")).unwrap();
    assert_ne!(first[4].0, margins(&other)[4].0);
}

/// Three shards of a certificate, merged, are the whole certificate; a missing or repeated shard
/// is refused by number.
#[test]
fn merged_shards_are_the_whole_certificate() {
    use deorbit::robust::Certificate;
    let s = set("[uncertain]\n\"contact.k_e\" = { scale = [0.8, 1.2] }\n\
                 impact_velocity = { ratio = [0.5, 2.0] }\n")
    .unwrap();
    let d = s.nominal_design();
    let part = |k| certify(&s, &d, "x", (Some(5), Some((k, 3))), &|_, _| {}).unwrap();
    let whole = certify(&s, &d, "x", (Some(5), None), &|_, _| {}).unwrap();
    let merged = Certificate::merge(vec![part(2), part(1), part(3)]).unwrap();
    let runs = |c: &Certificate| format!("{:?} {:?}", c.runs, c.worst);
    assert_eq!(runs(&merged), runs(&whole));
    assert_eq!(merged.runs.len(), 4 + 5);
    let missing = Certificate::merge(vec![part(1), part(3)]).unwrap_err();
    assert!(missing.contains("shard 2/3 is missing"), "{missing}");
    let twice = Certificate::merge(vec![part(1), part(1), part(3)]).unwrap_err();
    assert!(twice.contains("shard 1/3"), "{twice}");
}

/// The closed forms stand for the runs only where the loop is (41): not for a sampled, delayed
/// and noisy controller, nor for an uncertain target mass.
#[test]
fn the_closed_forms_stand_only_for_the_loop_of_eq_41() {
    let k_e = "[uncertain]\n\"contact.k_e\" = { scale = [0.8, 1.2] }\n";
    assert!(set(k_e).unwrap().closed_forms_suffice());
    let sampled = RobustSet::parse(
        &format!("scenario = \"sampled_control.toml\"\n{k_e}"),
        "set.toml",
        Path::new("examples"),
    )
    .unwrap();
    assert!(!sampled.closed_forms_suffice());
    let mass = set(&format!(
        "{k_e}\"target.mass\" = {{ scale = [0.8, 1.2] }}\n"
    ))
    .unwrap();
    assert!(!mass.closed_forms_suffice());
}
