//! A train of `N` cars as a system of models: per car a body (`car_body`)
//! on four levitation points (a magnet model each, `beam_mode` by default)
//! over a track input (`rail_step`), with every parameter made consistent:
//! each magnet is biased for its quarter of the body's weight
//! (`F_ext0 = M g / 4`), starts with that force at its suspension input, and
//! the body's springs are at their static length at the magnets' equilibrium
//! positions. Known nothing of SSP: [`super::ssd`] writes it.
//!
//! The connector names a replacement component must have are those of the
//! built-in models: a body with inputs `z_m1..4`, `dz_m1..4` and outputs
//! `F1..4`; a magnet with position states (or outputs) `z`, `dz` and inputs
//! `z_h`, `dz_h`, `F_ext`; a track with outputs `z_h1..4`, `dz_h1..4`.

use crate::dynamics::model::Model;
use crate::fmi::START_OFFSET_PREFIX;

/// The levitation points per car.
pub const POINTS: usize = 4;

/// One model in the system with the values its parameters and inputs start
/// with (those that differ from the model's defaults).
#[derive(Clone)]
pub struct Component {
    pub name: String,
    pub model: &'static dyn Model,
    /// `(name, value)` of parameters and inputs.
    pub values: Vec<(String, f64)>,
}

/// An output connected to an input: `(component, variable)` pairs.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    pub from: (String, String),
    pub to: (String, String),
}

/// A system of components and their connections.
#[derive(Clone)]
pub struct System {
    pub name: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    /// The default experiment's stop time, s.
    pub stop_time: f64,
}

impl System {
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }
}

/// Which component class a set value (`magnet.kp`) is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    Magnet,
    Body,
    Track,
}

impl Class {
    pub fn name(self) -> &'static str {
        match self {
            Class::Magnet => "magnet",
            Class::Body => "body",
            Class::Track => "track",
        }
    }
}

/// What the vehicle is made of.
pub struct Options {
    pub magnet: &'static dyn Model,
    pub body: &'static dyn Model,
    pub track: &'static dyn Model,
    pub cars: usize,
    /// Values set by the user: `(class, name, value)`; the class is `None`
    /// for a bare name (the first class that has it: magnet, body, track).
    pub sets: Vec<(Option<Class>, String, f64)>,
    /// Speed of the train, m/s: the track input's delays between the points.
    pub speed: f64,
    /// Distance between the centres of neighbouring cars, m.
    pub car_length: f64,
    pub stop: f64,
}

/// Errors in building a vehicle; each names the offending value or connector.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// An option (named as the field of [`Options`]) out of its range.
    #[error("{field} {message}")]
    Invalid { field: &'static str, message: String },
    #[error("{0}")]
    Argument(String),
    #[error("the {class} model {model} lacks {what} `{name}`, which a vehicle connects (see docs/ssp.md for the connectors)")]
    Connector { class: &'static str, model: String, what: &'static str, name: String },
    #[error("`{0}` is not a parameter or input of the magnet ({1}), the body ({2}) or the track ({3})")]
    UnknownName(String, String, String, String),
    #[error("{class}.{name} = {value} lies outside its range [{min}, {max}]")]
    OutOfRange { class: &'static str, name: String, value: f64, min: f64, max: f64 },
}

fn model_of(o: &Options, c: Class) -> &'static dyn Model {
    match c {
        Class::Magnet => o.magnet,
        Class::Body => o.body,
        Class::Track => o.track,
    }
}

/// A parameter, an input or a state's start offset (`start_offset.<state>`, an FMU parameter).
fn settable(m: &dyn Model, name: &str) -> bool {
    let i = m.info();
    i.param_index(name).is_some()
        || i.inputs.iter().any(|q| q.name == name)
        || name.strip_prefix(START_OFFSET_PREFIX).is_some_and(|s| i.state_index(s).is_some())
}

/// The user's values per class, each checked against its model.
fn values_by_class(o: &Options) -> Result<[Vec<(String, f64)>; 3], VehicleError> {
    let mut out: [Vec<(String, f64)>; 3] = Default::default();
    for (class, name, value) in &o.sets {
        if !value.is_finite() {
            return Err(VehicleError::Argument(format!("{name} = {value} is not finite")));
        }
        let class = match class {
            Some(c) => *c,
            None => [Class::Magnet, Class::Body, Class::Track]
                .into_iter()
                .find(|&c| settable(model_of(o, c), name))
                .ok_or_else(|| {
                    let list = |m: &dyn Model| {
                        let i = m.info();
                        let mut v: Vec<&str> = i.params.iter().map(|p| p.name).collect();
                        v.extend(i.inputs.iter().map(|q| q.name));
                        v.join(", ")
                    };
                    VehicleError::UnknownName(name.clone(), list(o.magnet), list(o.body), list(o.track))
                })?,
        };
        let m = model_of(o, class);
        if !settable(m, name) {
            return Err(VehicleError::Connector {
                class: class.name(),
                model: m.info().full_name(),
                what: "the parameter or input",
                name: name.clone(),
            });
        }
        if let Some(k) = m.info().param_index(name) {
            let p = &m.info().params[k];
            let (min, max) = p.bounds();
            if !p.admits(*value) {
                return Err(VehicleError::OutOfRange {
                    class: class.name(),
                    name: name.clone(),
                    value: *value,
                    min,
                    max,
                });
            }
        }
        let slot = &mut out[class as usize];
        slot.retain(|(n, _)| n != name);
        slot.push((name.clone(), *value));
    }
    Ok(out)
}

/// The parameter vector of `m` with `values` applied (inputs skipped).
fn params_with(m: &dyn Model, values: &[(String, f64)]) -> Vec<f64> {
    let info = m.info();
    let mut p = info.default_params();
    for (n, v) in values {
        if let Some(k) = info.param_index(n) {
            p[k] = *v;
        }
    }
    p
}

fn need(m: &dyn Model, class: Class, what: &'static str, name: &str, present: bool) -> Result<(), VehicleError> {
    if present {
        Ok(())
    } else {
        Err(VehicleError::Connector { class: class.name(), model: m.info().full_name(), what, name: name.into() })
    }
}

fn has_input(m: &dyn Model, name: &str) -> bool {
    m.info().inputs.iter().any(|q| q.name == name)
}

fn has_output(m: &dyn Model, name: &str) -> bool {
    let i = m.info();
    i.state_index(name).is_some() || i.outputs.iter().any(|q| q.name == name)
}

/// Builds the train: cars numbered from the front, `car<k>_body`,
/// `car<k>_magnet<j>`, `car<k>_track`.
pub fn vehicle(o: &Options) -> Result<System, VehicleError> {
    if o.cars == 0 || o.cars > 100 {
        return Err(VehicleError::Invalid { field: "cars", message: format!("= {} must lie in [1, 100]", o.cars) });
    }
    for (field, v) in [("speed", o.speed), ("car_length", o.car_length), ("stop", o.stop)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(VehicleError::Invalid { field, message: format!("= {v} must be positive") });
        }
    }
    let (mag, body, track) = (o.magnet, o.body, o.track);
    for n in ["z", "dz"] {
        need(mag, Class::Magnet, "the position output", n, has_output(mag, n))?;
    }
    for n in ["z_h", "dz_h", "F_ext"] {
        need(mag, Class::Magnet, "the input", n, has_input(mag, n))?;
    }
    need(mag, Class::Magnet, "the parameter", "F_ext0", mag.info().param_index("F_ext0").is_some())?;
    for j in 1..=POINTS {
        for n in [format!("z_m{j}"), format!("dz_m{j}")] {
            need(body, Class::Body, "the input", &n, has_input(body, &n))?;
        }
        need(body, Class::Body, "the output", &format!("F{j}"), has_output(body, &format!("F{j}")))?;
        need(
            body,
            Class::Body,
            "the parameter",
            &format!("x{j}"),
            body.info().param_index(&format!("x{j}")).is_some(),
        )?;
        need(
            body,
            Class::Body,
            "the parameter",
            &format!("z_ref{j}"),
            body.info().param_index(&format!("z_ref{j}")).is_some(),
        )?;
        for n in [format!("z_h{j}"), format!("dz_h{j}")] {
            need(track, Class::Track, "the output", &n, has_output(track, &n))?;
        }
    }
    for n in ["M", "g"] {
        need(body, Class::Body, "the parameter", n, body.info().param_index(n).is_some())?;
    }
    let [mut mag_v, body_v, track_v] = values_by_class(o)?;

    // the body's weight shared by its points, the magnets biased for it
    let bp = params_with(body, &body_v);
    let bi = body.info();
    let weight = bp[bi.param("M").map_err(|e| VehicleError::Argument(e.to_string()))?]
        * bp[bi.param("g").map_err(|e| VehicleError::Argument(e.to_string()))?];
    let share = weight / POINTS as f64;
    if !mag_v.iter().any(|(n, _)| n == "F_ext0") {
        mag_v.push(("F_ext0".into(), share));
    }
    // A magnet model's mass m is the levitated mass of its point: the magnet
    // plus its share of the load (Hu et al. 2020, Table 1). In the vehicle the
    // body carries the share through the suspension, so the magnet keeps the
    // rest, m - M/4: the levitated mass per point stays the model's.
    let mi = mag.info();
    if let Some(k) = mi.param_index("m") {
        if !mag_v.iter().any(|(n, _)| n == "m") {
            let body_mass = weight / bp[bi.param_index("g").expect("checked above")];
            let rest = mi.params[k].value - body_mass / POINTS as f64;
            if !(rest > 0.0) {
                return Err(VehicleError::Argument(format!(
                    "the magnet model's levitated mass m = {} kg does not exceed the body's share M/4 = {} kg; set magnet.m (the magnet's own mass) or a lighter body.M",
                    mi.params[k].value,
                    body_mass / POINTS as f64
                )));
            }
            mag_v.push(("m".into(), rest));
        }
    }
    let mp = params_with(mag, &mag_v);
    // a derived constant that is not finite is named by the equilibrium
    let pd = mag.pd(&mp);
    // the magnet at rest under the load its suspension input carries from the start
    let f_ext0 = mag_v.iter().find(|(n, _)| n == "F_ext0").map_or(share, |(_, v)| *v);
    let mut u_rest = mag.info().default_inputs(&mp);
    if let Some(k) = mag.info().inputs.iter().position(|i| i.name == "F_ext") {
        u_rest[k] = mag_v.iter().find(|(n, _)| n == "F_ext").map_or(f_ext0, |(_, v)| *v);
    }
    let x_eq = crate::dynamics::equilibrium::equilibrium_pd(mag, &pd, &u_rest)
        .map_err(|e| VehicleError::Argument(format!("the magnet: {e}")))?;
    let state_or_zero = |name: &str| mag.info().state_index(name).map_or(0.0, |k| x_eq[k]);
    let (z_eq, dz_eq) = (state_or_zero("z"), state_or_zero("dz"));
    let mut magnet_values = mag_v.clone();
    if !magnet_values.iter().any(|(n, _)| n == "F_ext") {
        magnet_values.push(("F_ext".into(), f_ext0));
    }

    let xs: Vec<f64> = (1..=POINTS).map(|j| bp[bi.param_index(&format!("x{j}")).expect("checked above")]).collect();
    let ti = track.info();
    let mut sys = System {
        name: format!("train of {} car{}", o.cars, if o.cars > 1 { "s" } else { "" }),
        components: vec![],
        connections: vec![],
        stop_time: o.stop,
    };
    for car in 1..=o.cars {
        let b = format!("car{car}_body");
        let t = format!("car{car}_track");
        let mut bv = body_v.clone();
        for j in 1..=POINTS {
            // the springs at their static length at the magnets' equilibrium (unless set)
            if !bv.iter().any(|(n, _)| *n == format!("z_ref{j}")) {
                bv.push((format!("z_ref{j}"), z_eq));
            }
            bv.push((format!("z_m{j}"), z_eq));
            bv.push((format!("dz_m{j}"), dz_eq));
        }
        sys.components.push(Component { name: b.clone(), model: body, values: bv });
        // the track: point j reaches a feature (x_1 - x_j)/v after point 1; car k's
        // front point (k - 1) car lengths behind the first car's
        let mut tv = track_v.clone();
        for j in 2..=POINTS {
            let name = format!("tau{j}");
            if ti.param_index(&name).is_some() && !track_v.iter().any(|(n, _)| *n == name) {
                tv.push((name, (xs[0] - xs[j - 1]) / o.speed));
            }
        }
        // a track of the distance along the guideway (`irregularity`): the car's
        // speed, and its front point's distance behind the first car's
        if ti.param_index("v").is_some() && !track_v.iter().any(|(n, _)| n == "v") {
            tv.push(("v".into(), o.speed));
        }
        if let Some(k) = ti.param_index("x_lag") {
            let base = track_v.iter().find(|(n, _)| n == "x_lag").map_or(ti.params[k].value, |(_, v)| *v);
            tv.retain(|(n, _)| n != "x_lag");
            tv.push(("x_lag".into(), base + (car - 1) as f64 * o.car_length));
        }
        if let Some(k) = ti.param_index("t_step") {
            let base = track_v.iter().find(|(n, _)| n == "t_step").map_or(ti.params[k].value, |(_, v)| *v);
            tv.retain(|(n, _)| n != "t_step");
            tv.push(("t_step".into(), base + (car - 1) as f64 * o.car_length / o.speed));
        }
        sys.components.push(Component { name: t.clone(), model: track, values: tv });
        for j in 1..=POINTS {
            let m = format!("car{car}_magnet{j}");
            sys.components.push(Component { name: m.clone(), model: mag, values: magnet_values.clone() });
            let c = |a: &str, x: &str, b2: &str, y: &str| Connection {
                from: (a.into(), x.into()),
                to: (b2.into(), y.into()),
            };
            sys.connections.push(c(&m, "z", &b, &format!("z_m{j}")));
            sys.connections.push(c(&m, "dz", &b, &format!("dz_m{j}")));
            sys.connections.push(c(&b, &format!("F{j}"), &m, "F_ext"));
            sys.connections.push(c(&t, &format!("z_h{j}"), &m, "z_h"));
            sys.connections.push(c(&t, &format!("dz_h{j}"), &m, "dz_h"));
        }
    }
    // the cars' magnets (and bodies) share their values: each distinct component checked once
    let mut checked: Vec<(&str, &Vec<(String, f64)>)> = Vec::new();
    for comp in &sys.components {
        let key = (comp.model.info().guid, &comp.values);
        if checked.contains(&key) {
            continue;
        }
        checked.push(key);
        admissible(comp)
            .map_err(|e| VehicleError::Argument(format!("{} ({}): {e}", comp.name, comp.model.info().full_name())))?;
    }
    Ok(sys)
}

/// What the component's FMU will do with the values written for it, done
/// before anything is written: every name one of its variables, every
/// parameter within its range ([`Scenario::with_values`]), its derived
/// constants and equilibrium finite, its delays within the integrator's
/// limits, and its start (the equilibrium plus any `start_offset.<state>`)
/// inside the model's constraints. An archive the FMUs would refuse at
/// instantiation (and libcosim abort on) is never written.
fn admissible(comp: &Component) -> Result<(), String> {
    use crate::dynamics::scenario::Scenario;
    let m = comp.model;
    let info = m.info();
    let (offsets, plain): (Vec<_>, Vec<_>) =
        comp.values.iter().cloned().partition(|(n, _)| n.starts_with(START_OFFSET_PREFIX));
    let sc = Scenario::with_values(m, &plain).map_err(|e| e.to_string())?;
    let mut x0 = sc.x0.clone();
    for (name, v) in &offsets {
        let state = &name[START_OFFSET_PREFIX.len()..];
        let k = info.state_index(state).ok_or_else(|| format!("`{name}` names no state of the model"))?;
        if !v.is_finite() {
            return Err(format!("{name} = {v} is not finite"));
        }
        x0[k] += v;
    }
    let mut sim =
        crate::dynamics::dde::Simulator::new(m, &sc.params, &x0, 0.0, Default::default()).map_err(|e| e.to_string())?;
    sim.set_inputs(&sc.inputs).map_err(|e| e.to_string())?;
    // the constraints at the start (an interval of length 0 integrates nothing)
    sim.advance(0.0).map_err(|e| format!("the start is not admissible: {e}"))
}
