//! FMI 2.0 Model Exchange of every FMU through the exported C functions: a host's own
//! integrator agrees with Co-Simulation, lift-off events are located where the load reaches
//! zero and the flags change at events only (a root exactly on zero too), bad arguments get fmi2Error and one log line, and the directional derivatives (both
//! interfaces) agree with central differences at random states, r = 0 and u_s = 0 included.
mod common;

use common::*;
use fmi_sys::fmi2 as c;
use tracked_vehicle::ffi::*;

/// The number of event indicators modelDescription.xml declares.
fn event_indicator_count(m: &Model) -> usize {
    let at = m.xml.find("numberOfEventIndicators=\"").expect("declared") + 25;
    m.xml[at..at + m.xml[at..].find('"').unwrap()]
        .parse()
        .unwrap()
}

fn event_info() -> c::fmi2EventInfo {
    c::fmi2EventInfo {
        newDiscreteStatesNeeded: 1,
        terminateSimulation: 1,
        nominalsOfContinuousStatesChanged: 1,
        valuesOfContinuousStatesChanged: 1,
        nextEventTimeDefined: 1,
        nextEventTime: 1.0,
    }
}

/// A Model Exchange instance, initialised with `params` (vehicle start values and parameters),
/// through one round of event iteration into continuous-time mode.
struct Me {
    h: Host,
    states: Vec<u32>,
    nz: usize,
}

impl Me {
    fn new(m: &'static Model, params: &[(&str, f64)]) -> Me {
        let mut h = Host::me_of(m);
        h.init(params);
        let (states, _) = h.state_vrs();
        let me = Me {
            nz: event_indicator_count(m),
            h,
            states,
        };
        me.event(None);
        me
    }

    fn nx(&self) -> usize {
        self.states.len()
    }

    /// Event mode (unless already there), new inputs, event iteration, continuous-time mode.
    fn event(&self, inputs: Option<&[f64]>) {
        // SAFETY: live component; the event info is writable.
        unsafe {
            let state_before = fmi2EnterEventMode(self.h.c);
            assert!(state_before == OK || state_before == ERROR);
            self.h.take(); // right after initialisation it is in event mode already: refused
            if let Some(u) = inputs {
                self.h.set_inputs(u);
            }
            let mut info = event_info();
            assert_eq!(fmi2NewDiscreteStates(self.h.c, &mut info), OK);
            assert_eq!(info.newDiscreteStatesNeeded, 0);
            assert_eq!(info.terminateSimulation, 0);
            assert_eq!(info.valuesOfContinuousStatesChanged, 0);
            assert_eq!(info.nextEventTimeDefined, 0);
            assert_eq!(
                fmi2EnterContinuousTimeMode(self.h.c),
                OK,
                "{:?}",
                self.h.take()
            );
        }
    }

    fn f(&self, t: f64, x: &[f64]) -> Vec<f64> {
        // SAFETY: live component.
        assert_eq!(unsafe { fmi2SetTime(self.h.c, t) }, OK);
        assert_eq!(self.h.set_states(x), OK, "{:?}", self.h.take());
        self.h.derivatives(self.nx())
    }

    /// One classical Runge-Kutta step.
    fn rk4(&self, t: f64, x: &[f64], h: f64) -> Vec<f64> {
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(a, b)| a + s * b).collect()
        };
        let k1 = self.f(t, x);
        let k2 = self.f(t + h / 2.0, &add(x, &k1, h / 2.0));
        let k3 = self.f(t + h / 2.0, &add(x, &k2, h / 2.0));
        let k4 = self.f(t + h, &add(x, &k3, h));
        (0..x.len())
            .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect()
    }

    fn indicators(&self, t: f64, x: &[f64]) -> Vec<f64> {
        self.f(t, x);
        self.h.event_indicators(self.nz)
    }
}

/// Piecewise-constant inputs of the varied manoeuvre: a new value every 0.1 s (turns of
/// changing direction and speed).
fn manoeuvre(m: &Model, k: usize) -> Vec<f64> {
    m.varying(7 * k)
}

#[test]
fn a_hosts_integrator_on_model_exchange_agrees_with_co_simulation() {
    for m in models() {
        // Co-Simulation at a tight tolerance.
        let mut cs = Host::of(m);
        cs.init(&[("relativeTolerance", 1e-10)]);
        let me = Me::new(m, &[]);
        // RK4 is stable up to h |lambda| = 2.8; TrackedVehicleTorque's sprocket-speed mode has
        // |lambda| ~ Rs^2 mu Fz / (eps J) ~ 1e5 1/s.
        let (n, dt, h) = (10, 0.1, 2e-5);
        let mut x = me.h.states(me.nx());
        let mut t = 0.0;
        for k in 0..n {
            cs.set_inputs(&manoeuvre(m, k));
            assert_eq!(cs.step(dt), OK, "{}: {:?}", m.id, cs.take());
            me.event(Some(&manoeuvre(m, k)));
            for _ in 0..(dt / h).round() as usize {
                x = me.rk4(t, &x, h);
                t += h;
            }
        }
        let (states, _) = me.h.state_vrs();
        for (i, &vr) in states.iter().enumerate() {
            let name = &m.vars.iter().find(|v| v.vr == vr).unwrap().name;
            let want = cs.get(name);
            let scale = want.abs().max(1.0);
            assert!(
                (x[i] - want).abs() <= 1e-6 * scale,
                "{}: {name} = {} by RK4 on Model Exchange, {want} by Co-Simulation",
                m.id,
                x[i]
            );
        }
    }
}

#[test]
fn lift_off_is_an_event_located_where_the_load_reaches_zero() {
    for id in ["TrackedVehicle", "TrackedVehicleTorque"] {
        let m = model(id);
        let params: &[(&str, f64)] = &[("cgHeight", 2.0), ("u", 5.6)];
        let me = Me::new(m, params);
        let (wl, wr) = tracked_vehicle::physics::sprocket_speeds(1.69, 5.6, 0.3);
        let mut x = me.h.states(me.nx());
        let inputs = if id == "TrackedVehicle" {
            vec![wl, wr]
        } else {
            // The sprockets at the speeds of the turn, driven by their load torques there.
            (x[6], x[7]) = (wl, wr);
            assert_eq!(me.h.set_states(&x), OK);
            vec![
                me.h.get("sprocketTorqueLeft"),
                me.h.get("sprocketTorqueRight"),
            ]
        };
        me.event(Some(&inputs));
        let (mut t, h) = (0.0, 1e-4);
        let mut z = me.indicators(t, &x);
        assert!(
            z.iter().all(|&z| z > 0.0),
            "{id}: both tracks loaded at the start"
        );
        let mut located = None;
        while t < 3.0 && located.is_none() {
            let x1 = me.rk4(t, &x, h);
            let z1 = me.indicators(t + h, &x1);
            if let Some(k) = (0..me.nz).find(|&k| z[k] > 0.0 && z1[k] <= 0.0) {
                // Bisection on the step, as an importer's root finder does.
                let (mut lo, mut hi) = (0.0, h);
                while hi - lo > 1e-12 {
                    let mid = 0.5 * (lo + hi);
                    if me.indicators(t + mid, &me.rk4(t, &x, mid))[k] > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let xe = me.rk4(t, &x, hi);
                let ze = me.indicators(t + hi, &xe);
                let weight = 8000.0 * 9.81;
                assert!(
                    ze[k].abs() < 1e-5 * weight,
                    "{id}: load {} at the event",
                    ze[k]
                );
                let names = ["liftOffLeft", "liftOffRight"];
                let flag = || me.h.get_bool(names[k]);
                // A discrete output changes in Event Mode only: past the root, in
                // Continuous-Time Mode, the flag still says what it said at the last event.
                assert!(!flag(), "{id}: {} before the event", names[k]);
                // The event: the flag follows, and logEvents says so.
                // SAFETY: live component; the event info is writable.
                unsafe {
                    assert_eq!(fmi2EnterEventMode(me.h.c), OK);
                    assert!(flag(), "{id}: {} at the event", names[k]);
                    let mut info = event_info();
                    assert_eq!(fmi2NewDiscreteStates(me.h.c, &mut info), OK);
                    assert_eq!(info.newDiscreteStatesNeeded, 0);
                    assert_eq!(fmi2EnterContinuousTimeMode(me.h.c), OK);
                }
                assert!(flag(), "{id}: {} after the event", names[k]);
                located = Some(t + hi);
            }
            (x, z, t) = (x1, z1, t + h);
        }
        assert!(
            located.is_some(),
            "{id}: mu H / C = 2.1 in a hard turn: a track must lift"
        );
    }
}

#[test]
fn model_exchange_refuses_bad_arguments_and_wrong_modes_with_one_log_line() {
    for m in models() {
        let me = Me::new(m, &[]);
        let (c, nx, nz) = (me.h.c, me.nx(), me.nz);
        let mut x = me.h.states(nx);
        let bad_len = nx + 1;
        let mut long = vec![0.0; bad_len];
        // SAFETY: every array is at least as long as the length passed, or NULL.
        unsafe {
            assert_eq!(fmi2GetDerivatives(c, long.as_mut_ptr(), bad_len), ERROR);
            me.h.one_error(&["fmi2GetDerivatives", &format!("nx = {bad_len}")]);
            assert_eq!(fmi2GetDerivatives(c, std::ptr::null_mut(), nx), ERROR);
            me.h.one_error(&["fmi2GetDerivatives", "NULL"]);
        }
        let me = Me::new(m, &[]);
        let c = me.h.c;
        unsafe {
            assert_eq!(fmi2GetEventIndicators(c, long.as_mut_ptr(), nz + 1), ERROR);
            me.h.one_error(&["fmi2GetEventIndicators", "numberOfEventIndicators"]);
        }
        let me = Me::new(m, &[]);
        x[nx - 1] = f64::NAN;
        assert_eq!(me.h.set_states(&x), ERROR);
        me.h.one_error(&["fmi2SetContinuousStates", "NaN"]);
        let me = Me::new(m, &[]);
        // SAFETY: live component, no arrays.
        unsafe {
            assert_eq!(fmi2DoStep(me.h.c, 0.0, 0.1, 0), ERROR);
            me.h.one_error(&["fmi2DoStep", "Model Exchange"]);
        }
        let me = Me::new(m, &[]);
        let mut info = event_info();
        // SAFETY: live component, a writable event info.
        unsafe {
            assert_eq!(fmi2NewDiscreteStates(me.h.c, &mut info), ERROR);
            me.h.one_error(&["fmi2NewDiscreteStates", "continuousTimeMode"]);
        }
        let me = Me::new(m, &[]);
        // SAFETY: live component.
        unsafe {
            assert_eq!(fmi2SetTime(me.h.c, f64::INFINITY), ERROR);
            me.h.one_error(&["fmi2SetTime", "inf"]);
        }
        // Co-Simulation refuses the Model Exchange functions.
        let cs = Host::initialised_of(m);
        // SAFETY: live component.
        unsafe {
            assert_eq!(fmi2EnterEventMode(cs.c), ERROR);
            cs.one_error(&["fmi2EnterEventMode", "Co-Simulation"]);
        }
        // The state of an instance in error comes back with fmi2SetFMUstate.
        let me = Me::new(m, &[]);
        let saved = me.h.get_state();
        assert_eq!(me.h.set_states(&vec![f64::NAN; nx]), ERROR);
        me.h.take();
        assert_eq!(me.h.set_state_only(saved), OK);
        assert_eq!(me.h.states(nx), me.h.states(nx));
        assert_eq!(me.h.set_states(&me.h.states(nx)), OK);
        // A state serialized by a Model Exchange instance is refused by a Co-Simulation one.
        let bytes = me.h.serialize(saved);
        let cs = Host::initialised_of(m);
        let s = cs.deserialize(&bytes);
        assert_eq!(cs.set_state_only(s), ERROR);
        cs.one_error(&["fmi2SetFMUstate", "continuousTimeMode"]);
    }
}

/// A deterministic pseudo-random number in [-1, 1).
fn rand(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Random states of `m` of ordinary magnitudes, with the special cases r = 0 and u_s = 0
/// (a track rolling without sliding) among them; and inputs.
fn random_points(m: &Model, me: &Me, n: usize) -> Vec<(Vec<f64>, Vec<f64>)> {
    let mut seed = 17;
    let names: Vec<String> = me
        .states
        .iter()
        .map(|&vr| m.vars.iter().find(|v| v.vr == vr).unwrap().name.clone())
        .collect();
    (0..n)
        .map(|k| {
            let mut x: Vec<f64> = names
                .iter()
                .map(|name| match name.as_str() {
                    "X" | "Y" => 50.0 * rand(&mut seed),
                    "psi" => 3.0 * rand(&mut seed),
                    "u" => 4.0 + 3.0 * rand(&mut seed),
                    "v" => 0.5 * rand(&mut seed),
                    "r" => 0.5 * rand(&mut seed),
                    n if n.starts_with("omega") => 12.0 + 6.0 * rand(&mut seed),
                    _ => 0.5 * rand(&mut seed), // controller integrals
                })
                .collect();
            let mut u: Vec<f64> = m
                .inputs()
                .iter()
                .map(|v| typical(v) * (1.0 + 0.3 * rand(&mut seed)))
                .collect();
            let at = |s: &str| names.iter().position(|n| n == s);
            if let (Some(iu), Some(ir)) = (at("u"), at("r")) {
                if k % 3 == 1 {
                    x[ir] = 0.0;
                }
                if k % 3 == 2 {
                    // u_s = u + C r - Rs omega_l = 0 for the left track.
                    let omega = (x[iu] + 0.858 * x[ir]) / 0.3;
                    match at("omegaLeft") {
                        Some(i) => x[i] = omega,
                        None => u[0] = omega,
                    }
                }
            }
            (x, u)
        })
        .collect()
}

/// The Real outputs' value references.
fn real_outputs(m: &Model) -> Vec<u32> {
    m.of_type(Type::Real)
        .filter(|v| v.causality == "output")
        .map(|v| v.vr)
        .collect()
}

/// Central differences `d` of a function `f` at step `s`.
struct Fd {
    d: Vec<f64>,
    f: Vec<f64>,
    s: f64,
    /// `|d(s) - d(s/2)|`: the reference's own error where rounding dominates it. That rounding
    /// is of the terms an output is summed from, not of the output: yawAcceleration in a
    /// steady state is a near-zero sum of moments of some 1e4 N.m.
    noise: Vec<f64>,
    /// The two step sizes' differences disagree by more than their rounding and 1 %: a jump
    /// or kink within the step (turnRadius saturates at r = 0), no derivative to compare with.
    rough: Vec<bool>,
}

/// Central differences of `at` (Richardson-extrapolated: error O(s^4)) at step `s`.
fn richardson(at: impl Fn(f64) -> Vec<f64>, s: f64) -> Fd {
    let central = |s: f64| -> Vec<f64> {
        let (a, b) = (at(s), at(-s));
        a.iter().zip(&b).map(|(a, b)| (a - b) / (2.0 * s)).collect()
    };
    let (d1, d2) = (central(s), central(s / 2.0));
    let f = at(0.0);
    Fd {
        d: d1
            .iter()
            .zip(&d2)
            .map(|(a, b)| (4.0 * b - a) / 3.0)
            .collect(),
        rough: (0..f.len())
            .map(|i| {
                let rounding = 100.0 * f64::EPSILON * f[i].abs() / s;
                (d1[i] - d2[i]).abs() > 1e-2 * d1[i].abs().max(d2[i].abs()) + rounding
            })
            .collect(),
        noise: d1.iter().zip(&d2).map(|(a, b)| (a - b).abs()).collect(),
        f,
        s,
    }
}

/// `dd[j][i]` (unknown i along known j) against the differences `fd[j] = (values, steps)`:
/// relative 1e-6, an entry far below its unknown's largest sensitivity to within 1e-9 of that,
/// and no closer than the differences' own rounding (`|f| eps / s`, and the two steps'
/// disagreement) allows.
/// Returns the number of entries compared.
fn agree(
    m: &Model,
    unknowns: &[u32],
    knowns: &[u32],
    fd: &[Fd],
    dd: &[Vec<f64>],
    at: &str,
) -> usize {
    let name = |vr: u32| &m.vars.iter().find(|v| v.vr == vr).unwrap().name;
    let mut compared = 0;
    for i in 0..unknowns.len() {
        let largest = fd.iter().map(|col| col.d[i].abs()).fold(0.0, f64::max);
        for j in 0..knowns.len() {
            if fd[j].rough[i] {
                continue;
            }
            compared += 1;
            let (got, want) = (dd[j][i], fd[j].d[i]);
            let rounding = 100.0 * f64::EPSILON * fd[j].f[i].abs() / fd[j].s;
            let tol = 1e-6 * want.abs() + 1e-9 * largest + rounding + fd[j].noise[i] + 1e-12;
            assert!(
                (got - want).abs() <= tol,
                "{}: d {} / d {} = {got}, central differences {want} at {at}",
                m.id,
                name(unknowns[i]),
                name(knowns[j]),
            );
        }
    }
    compared
}

/// The directional derivatives of every derivative and output along each state and input, at
/// random states, against central differences (Richardson-extrapolated), relative 1e-6.
#[test]
fn directional_derivatives_agree_with_central_differences() {
    for m in models() {
        let me = Me::new(m, &[]);
        let (states, ders) = me.h.state_vrs();
        let inputs: Vec<u32> = m.inputs().iter().map(|v| v.vr).collect();
        let outputs = real_outputs(m);
        let unknowns: Vec<u32> = ders.iter().chain(&outputs).copied().collect();
        let values = |x: &[f64], u: &[f64]| -> Vec<f64> {
            me.h.set_inputs(u);
            assert_eq!(me.h.set_states(x), OK);
            let mut out = me.h.derivatives(me.nx());
            out.extend(outputs.iter().map(|&vr| {
                let name = &m.vars.iter().find(|v| v.vr == vr).unwrap().name;
                me.h.get(name)
            }));
            out
        };
        let knowns: Vec<u32> = states.iter().chain(&inputs).copied().collect();
        let mut points = 0;
        for (x, u) in random_points(m, &me, 12) {
            me.h.set_inputs(&u);
            assert_eq!(me.h.set_states(&x), OK);
            // Away from a switch (the derivative jumps there).
            let z = me.h.event_indicators(me.nz);
            if z.iter().any(|z| z.abs() < 1.0) {
                continue;
            }
            let mut fd = Vec::new();
            let mut dd = Vec::new();
            for (j, &known) in knowns.iter().enumerate() {
                let base: Vec<f64> = x.iter().chain(&u).copied().collect();
                // Below the slip regularisation (1 mm/s) where the forces bend.
                let step = 1e-5 * base[j].abs().max(1e-1);
                let at = |d: f64| {
                    let mut p = base.clone();
                    p[j] += d;
                    values(&p[..x.len()], &p[x.len()..])
                };
                fd.push(richardson(at, step));
                me.h.set_inputs(&u);
                assert_eq!(me.h.set_states(&x), OK);
                dd.push(me.h.directional(&unknowns, &[known], &[1.0]));
            }
            let n = unknowns.len() * knowns.len();
            let compared = agree(
                m,
                &unknowns,
                &knowns,
                &fd,
                &dd,
                &format!("x = {x:?}, u = {u:?}"),
            );
            assert!(
                compared >= n * 95 / 100,
                "{}: {compared} of {n} entries smooth",
                m.id
            );
            points += 1;
            // A combined seed is the sum of the columns.
            let seed: Vec<f64> = (0..knowns.len()).map(|j| 1.0 / (1.0 + j as f64)).collect();
            let all = me.h.directional(&unknowns, &knowns, &seed);
            for i in (0..unknowns.len()).filter(|&i| fd.iter().all(|col| !col.rough[i])) {
                let sum: f64 = (0..knowns.len()).map(|j| seed[j] * dd[j][i]).sum::<f64>();
                let scale: f64 = (0..knowns.len()).map(|j| (seed[j] * dd[j][i]).abs()).sum();
                assert!(
                    (all[i] - sum).abs() <= 1e-9 * scale + 1e-300,
                    "{}: {} vs {sum}",
                    m.id,
                    all[i]
                );
            }
        }
        assert!(
            points >= 8,
            "{}: only {points} of 12 points away from a switch",
            m.id
        );
    }
}

#[test]
fn co_simulation_directional_derivatives_are_of_outputs_by_inputs() {
    for m in models() {
        let mut cs = Host::initialised_of(m);
        cs.set_inputs(&m.steady());
        assert_eq!(cs.step(0.05), OK);
        let inputs: Vec<u32> = m.inputs().iter().map(|v| v.vr).collect();
        let outputs = real_outputs(m);
        let u = m.steady();
        let mut fd = Vec::new();
        let mut dd = Vec::new();
        for (j, &known) in inputs.iter().enumerate() {
            dd.push(cs.directional(&outputs, &[known], &[1.0]));
            let at = |d: f64| -> Vec<f64> {
                let mut p = u.clone();
                p[j] += d;
                cs.set_inputs(&p);
                outputs
                    .iter()
                    .map(|&vr| cs.get(&m.vars.iter().find(|v| v.vr == vr).unwrap().name))
                    .collect()
            };
            // 1e-4: yawAcceleration is a near-zero sum of 1e4 N.m moments, whose rounding
            // over a smaller step swamps its 1e-7 derivative (Richardson keeps the step's
            // truncation at O(s^4)).
            fd.push(richardson(at, 1e-4 * u[j].abs().max(1e-1)));
            cs.set_inputs(&u);
        }
        let compared = agree(m, &outputs, &inputs, &fd, &dd, "a communication point");
        assert!(
            compared >= outputs.len() * inputs.len() * 95 / 100,
            "{}",
            m.id
        );
        // A state is no Known at a communication point, a parameter never.
        let (states, ders) = cs.state_vrs();
        let param = m.parameters().find(|v| v.ty == Type::Real).unwrap();
        let mut out = [0.0];
        let saved = cs.get_state();
        for (known, unknown, what) in [
            (states[0], outputs[0], "a state is a Known only"),
            (
                param.vr,
                outputs[0],
                &*format!("vKnown_ref[0] = {}", param.vr),
            ),
            (inputs[0], ders[0], "a state derivative is an Unknown only"),
            (inputs[0], 1_000_000, "1000000 is not a value reference"),
        ] {
            // SAFETY: arrays of one.
            let s = unsafe {
                fmi2GetDirectionalDerivative(cs.c, &unknown, 1, &known, 1, &1.0, out.as_mut_ptr())
            };
            assert_eq!(s, ERROR);
            cs.one_error(&["fmi2GetDirectionalDerivative", what]);
            assert_eq!(cs.set_state_only(saved), OK); // back out of error
        }
    }
}

#[test]
fn a_landing_located_exactly_at_zero_load_puts_the_track_down_at_that_event() {
    // A root at exactly z = 0 is still in the `z <= 0` domain, though the importer stopped
    // there to cross it (fmpy's CVode did). The flag must take the domain the state enters
    // there: after a restart at z = 0 the importer's root finder never reports the crossing.
    let m = model("TrackedVehicle");
    let me = Me::new(m, &[("cgHeight", 2.0), ("u", 5.6)]);
    let (wl, wr) = tracked_vehicle::physics::sprocket_speeds(1.69, 5.6, 0.3);
    me.event(Some(&[wl, wr]));
    let names = ["liftOffLeft", "liftOffRight"];
    let flag = |k: usize| me.h.get_bool(names[k]);
    let mut x = me.h.states(me.nx());
    let (mut t, h) = (0.0, 1e-3);
    let mut z = me.indicators(t, &x);
    // RK4 to the first landing; a lift-off on the way is taken as an event where it is seen.
    let (k, t0, x0, z0) = loop {
        assert!(t < 10.0, "a lifted track lands within 10 s");
        let x1 = me.rk4(t, &x, h);
        let z1 = me.indicators(t + h, &x1);
        if let Some(k) = (0..me.nz).find(|&k| z[k] <= 0.0 && z1[k] > 0.0) {
            break (k, t, x, z[k]);
        }
        if (0..me.nz).any(|k| z[k] > 0.0 && z1[k] <= 0.0) {
            me.event(None);
        }
        (x, z, t) = (x1, z1, t + h);
    };
    assert!(flag(k), "lifted before the landing");
    // Bisection to the first point past the root, then a scan of u, v and r by ulps around
    // it for a state whose indicator is exactly zero.
    let (mut lo, mut hi) = (0.0, h);
    while hi - lo > 1e-15 {
        let mid = 0.5 * (lo + hi);
        let past = me.indicators(t0 + mid, &me.rk4(t0, &x0, mid))[k] > 0.0;
        (lo, hi) = if past { (lo, mid) } else { (mid, hi) };
    }
    assert!(z0 <= 0.0);
    let (te, xe) = (t0 + hi, me.rk4(t0, &x0, hi));
    let (states, _) = me.h.state_vrs();
    let at = |name: &str| states.iter().position(|&vr| vr == me.h.vr(name)).unwrap();
    let on_zero = ["u", "v", "r"]
        .iter()
        .flat_map(|name| (-2000i64..2000).map(move |d| (at(name), d)))
        .map(|(i, d)| {
            let mut xs = xe.clone();
            xs[i] = f64::from_bits(xs[i].to_bits().wrapping_add_signed(d));
            xs
        })
        .find(|xs| me.indicators(te, xs)[k] == 0.0)
        .expect("a state on the indicator's zero near the landing");
    // The indicator rises through zero there, and in Continuous-Time Mode the flag holds.
    let ahead = me.rk4(te, &on_zero, 1e-6);
    assert!(me.indicators(te + 1e-6, &ahead)[k] > 0.0);
    assert_eq!(me.indicators(te, &on_zero)[k], 0.0);
    assert!(flag(k), "{}: held between events", names[k]);
    // SAFETY: live component; the event info is writable.
    unsafe {
        assert_eq!(fmi2EnterEventMode(me.h.c), OK);
        assert!(!flag(k), "{}: down at the event", names[k]);
        let mut info = event_info();
        assert_eq!(fmi2NewDiscreteStates(me.h.c, &mut info), OK);
        assert_eq!(fmi2EnterContinuousTimeMode(me.h.c), OK);
    }
    assert!(!flag(k), "{}: down after the event", names[k]);
    me.indicators(te + 1e-6, &ahead);
    assert!(!flag(k), "{}: down past the event", names[k]);
}
