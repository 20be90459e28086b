//! An integration method defined here alone (Heun's explicit trapezoid rule, fixed step, with a
//! cubic-Hermite dense output) drives the paper's example through `IntegratorKind::Custom`:
//! the engine needs no change for a new method.

use std::sync::Arc;

use deorbit_sim::{
    Integrator, IntegratorKind, IntegratorMethod, RateFn, Scenario, SimError, TraceOptions, Trial,
    simulate,
};

#[derive(Debug)]
struct HeunMethod {
    dt: f64,
}

impl IntegratorMethod for HeunMethod {
    fn name(&self) -> &str {
        "heun"
    }
    fn build(&self, dim: usize) -> Box<dyn Integrator> {
        let v = || vec![0.0; dim];
        Box::new(Heun {
            dt: self.dt,
            k1: v(),
            k2: v(),
            end: v(),
            end_rate: v(),
            h: self.dt,
        })
    }
    fn largest_step(&self) -> f64 {
        self.dt
    }
    fn settings(&self) -> Vec<(&'static str, f64)> {
        vec![("dt", self.dt)]
    }
}

struct Heun {
    dt: f64,
    k1: Vec<f64>,
    k2: Vec<f64>,
    end: Vec<f64>,
    end_rate: Vec<f64>,
    h: f64,
}

impl Heun {
    fn second_stage(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        let xi: Vec<f64> = self.k1.iter().map(|k| h * k).collect();
        f(t + h, &xi, &mut self.k2)?;
        for i in 0..self.end.len() {
            self.end[i] = 0.5 * h * (self.k1[i] + self.k2[i]);
        }
        Ok(())
    }
}

impl Integrator for Heun {
    fn next_step(&self) -> f64 {
        self.dt
    }
    fn attempt(
        &mut self,
        t: f64,
        h: f64,
        _scale: &[f64],
        f: &mut RateFn<'_>,
    ) -> Result<Trial, SimError> {
        let zero = vec![0.0; self.k1.len()];
        f(t, &zero, &mut self.k1)?;
        self.second_stage(t, h, f)?;
        Ok(Trial::Accepted)
    }
    fn shorten(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        self.second_stage(t, h, f)
    }
    fn end_offset(&self) -> &[f64] {
        &self.end
    }
    fn first_rate(&self) -> &[f64] {
        &self.k1
    }
    fn prepare_dense(&mut self, t: f64, h: f64, f: &mut RateFn<'_>) -> Result<(), SimError> {
        let end = self.end.clone();
        f(t + h, &end, &mut self.end_rate)?;
        self.h = h;
        Ok(())
    }
    fn dense_offset(&self, theta: f64, out: &mut [f64]) {
        deorbit_sim::hermite_offset(theta, self.h, &self.k1, &self.end, &self.end_rate, out);
    }
    fn accept(&mut self, _h: f64, _event: bool, _end_rate: &[f64]) {}
    fn restart(&mut self) {}
}

#[test]
fn a_method_defined_outside_the_engine_runs_the_paper_example() {
    let mut s = Scenario::paper_planar().unwrap();
    s.trace = TraceOptions::default();
    s.integrator = IntegratorKind::Custom(Arc::new(HeunMethod { dt: 2e-3 }));
    let r = simulate(&s, |_| {}).unwrap().summary;
    let d = r.design;
    let (u57, _) = d.undershoot().unwrap();
    let (u, _) = r.first_undershoot.unwrap();
    println!(
        "heun: impact {:e} (v_d {:e}), undershoot {u:e} (eq. 57 {u57:e}), steady {:e}, {} steps",
        r.impact_velocity.unwrap(),
        d.v_d,
        r.steady_state_error.unwrap(),
        r.steps
    );
    assert!(r.contact_made && !r.contact_lost);
    assert!((r.impact_velocity.unwrap() - d.v_d).abs() < 1e-3 * d.v_d);
    assert!((u - u57).abs() < 1e-2 * d.e_ss);
    assert!((r.steady_state_error.unwrap() - d.e_ss).abs() < 1e-2 * d.e_ss);
    // A bad setting is refused by name.
    s.integrator = IntegratorKind::Custom(Arc::new(HeunMethod { dt: -1.0 }));
    match simulate(&s, |_| {}) {
        Err(SimError::Invalid { setting, .. }) => assert_eq!(setting, deorbit_sim::Setting::Dt),
        other => panic!("{other:?}"),
    }
}
