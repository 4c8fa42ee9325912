//! The FMI 2.0 view of a generated model: which variable has which value
//! reference, causality and unit. Shared by the modelDescription writer, the
//! packager and the FMU runtime (crate `maglev-fmu`); the models and the
//! analysis know nothing of it.

#[cfg(feature = "tools")]
pub mod crosscheck;
#[cfg(feature = "tools")]
pub mod description;
#[cfg(feature = "tools")]
pub mod glibc;
#[cfg(feature = "tools")]
pub mod package;
pub mod units;

use std::borrow::Cow;

use crate::dynamics::model::{Model, ModelInfo};

/// The log categories every FMU declares (`LogCategories` in the model
/// description) and its runtime logs under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogCategory {
    StatusWarning,
    StatusDiscard,
    StatusError,
    StatusFatal,
    Calls,
}

impl LogCategory {
    pub const ALL: [LogCategory; 5] = [
        LogCategory::StatusWarning,
        LogCategory::StatusDiscard,
        LogCategory::StatusError,
        LogCategory::StatusFatal,
        LogCategory::Calls,
    ];

    /// The name in the model description.
    pub fn name(self) -> &'static str {
        match self {
            LogCategory::StatusWarning => "logStatusWarning",
            LogCategory::StatusDiscard => "logStatusDiscard",
            LogCategory::StatusError => "logStatusError",
            LogCategory::StatusFatal => "logStatusFatal",
            LogCategory::Calls => "logCalls",
        }
    }

    /// What the category logs, in the words of an FMU of `version`.
    pub fn description_in(self, version: Version) -> &'static str {
        match (self, version) {
            (LogCategory::StatusWarning, _) => "warnings",
            (LogCategory::StatusDiscard, Version::Fmi2) => {
                "steps that end in fmi2Discard (a physical limit was reached)"
            }
            (LogCategory::StatusDiscard, Version::Fmi3) => {
                "steps that end in fmi3Discard (a physical limit was reached)"
            }
            (LogCategory::StatusError, _) => "errors: wrong calls and invalid values",
            (LogCategory::StatusFatal, _) => "fatal errors",
            (LogCategory::Calls, Version::Fmi2) => {
                "every call of an fmi2 function (off unless fmi2SetDebugLogging names it)"
            }
            (LogCategory::Calls, Version::Fmi3) => {
                "every call of an fmi3 function (off unless fmi3SetDebugLogging names it)"
            }
        }
    }

    pub fn from_name(name: &str) -> Option<LogCategory> {
        LogCategory::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// What an FMI variable stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Model parameter `i` (delays included).
    Param(usize),
    /// Integrator setting.
    Solver(SolverVar),
    /// State `i` (an output whose start value is the initial state).
    State(usize),
    /// Model output `i`.
    Output(usize),
    /// Input `i`.
    Input(usize),
    /// The offset of state `i`'s start from the equilibrium (or from the
    /// start set for the state), a parameter: the way SSP tools, which set
    /// only parameters and inputs, start a model disturbed.
    StartOffset(usize),
    /// The linear stability of the equilibrium at the parameters in force
    /// (`analysis::margin`), an output recomputed when they change.
    Stability(StabilityVar),
}

/// The stability outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StabilityVar {
    /// `stability.rightmost`: the real part of the rightmost characteristic root, 1/s.
    Rightmost,
    /// `stability.critical_delay.<d>`: the smallest value of the `k`-th
    /// declared delay parameter (`ModelInfo::delay_params`) at which the
    /// equilibrium loses stability, s; +inf where none.
    CriticalDelay(usize),
}

/// What the stability outputs' names begin with.
pub const STABILITY_PREFIX: &str = "stability.";

/// The name of state `name`'s start-offset parameter.
pub fn start_offset_name(state: &str) -> String {
    format!("{START_OFFSET_PREFIX}{state}")
}

/// What the start-offset parameters' names begin with (structured naming:
/// `start_offset.za` is the offset of `za`).
pub const START_OFFSET_PREFIX: &str = "start_offset.";

/// Integrator settings exposed as parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverVar {
    Rtol,
    Atol,
    HMax,
    Rk4Step,
}

impl SolverVar {
    pub const ALL: [SolverVar; 4] = [SolverVar::Rtol, SolverVar::Atol, SolverVar::HMax, SolverVar::Rk4Step];

    pub fn name(self) -> &'static str {
        match self {
            SolverVar::Rtol => "solver.rtol",
            SolverVar::Atol => "solver.atol",
            SolverVar::HMax => "solver.h_max",
            SolverVar::Rk4Step => "solver.rk4_step",
        }
    }

    pub fn default_value(self) -> f64 {
        match self {
            SolverVar::Rtol => 1e-6,
            SolverVar::Atol => 1e-9,
            SolverVar::HMax => 0.01,
            SolverVar::Rk4Step => 1e-4,
        }
    }

    /// The values the integrator accepts (`dynamics::dde::limits`), declared as min and max.
    pub fn range(self) -> (f64, f64) {
        use crate::dynamics::dde::limits;
        match self {
            SolverVar::Rtol => limits::RTOL,
            SolverVar::Atol => limits::ATOL,
            SolverVar::HMax | SolverVar::Rk4Step => limits::STEP,
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            SolverVar::Rtol => "1",
            SolverVar::Atol => "1",
            SolverVar::HMax | SolverVar::Rk4Step => "s",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            SolverVar::Rtol => "relative tolerance of the adaptive Dormand-Prince 5(4) integrator",
            SolverVar::Atol => "absolute tolerance, in the SI units of each state",
            SolverVar::HMax => "largest internal step",
            SolverVar::Rk4Step => "step of the fixed-step RK4 integrator (solver.method = 1)",
        }
    }
}

/// The FMI version of an FMU: 2.0 or 3.0 Co-Simulation, the same variables
/// by the same names and Float64 value references in both.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Version {
    Fmi2,
    Fmi3,
}

impl Version {
    pub const ALL: [Version; 2] = [Version::Fmi2, Version::Fmi3];

    /// `fmiVersion` in the model description.
    pub fn number(self) -> &'static str {
        match self {
            Version::Fmi2 => "2.0",
            Version::Fmi3 => "3.0",
        }
    }

    /// The version of a command-line number, `2` or `3`.
    pub fn from_major(major: u32) -> Option<Version> {
        match major {
            2 => Some(Version::Fmi2),
            3 => Some(Version::Fmi3),
            _ => None,
        }
    }
}

impl std::fmt::Display for Version {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FMI {}", self.number())
    }
}

/// Name of the Integer variable selecting the integrator.
pub const METHOD_NAME: &str = "solver.method";
/// Name of FMI 3.0's independent variable.
pub const TIME_NAME: &str = "time";

/// The Real variables of an FMU, in value-reference order.
#[derive(Clone, Debug)]
pub struct Layout {
    pub info: &'static ModelInfo,
    pub roles: Vec<Role>,
}

impl Layout {
    pub fn new(model: &dyn Model) -> Self {
        let info = model.info();
        let mut roles = Vec::new();
        roles.extend((0..info.params.len()).map(Role::Param));
        roles.extend(SolverVar::ALL.iter().map(|&s| Role::Solver(s)));
        roles.extend((0..info.n_states()).map(Role::State));
        roles.extend((0..info.outputs.len()).map(Role::Output));
        roles.extend((0..info.inputs.len()).map(Role::Input));
        // last, so that the other value references stay as they were
        roles.extend((0..info.n_states()).map(Role::StartOffset));
        roles.push(Role::Stability(StabilityVar::Rightmost));
        roles.extend((0..info.delay_params().len()).map(|k| Role::Stability(StabilityVar::CriticalDelay(k))));
        Layout { info, roles }
    }

    /// Value reference of a role.
    pub fn vr(&self, role: Role) -> u32 {
        self.roles.iter().position(|&r| r == role).expect("every role has a value reference") as u32
    }

    pub fn role(&self, vr: u32) -> Option<Role> {
        self.roles.get(vr as usize).copied()
    }

    pub fn name(&self, role: Role) -> Cow<'static, str> {
        let i = self.info;
        match role {
            Role::Param(k) => i.params[k].name.into(),
            Role::Solver(s) => s.name().into(),
            Role::State(k) => i.states[k].name.into(),
            Role::Output(k) => i.outputs[k].name.into(),
            Role::Input(k) => i.inputs[k].name.into(),
            Role::StartOffset(k) => start_offset_name(i.states[k].name).into(),
            Role::Stability(StabilityVar::Rightmost) => format!("{STABILITY_PREFIX}rightmost").into(),
            Role::Stability(StabilityVar::CriticalDelay(k)) => {
                format!("{STABILITY_PREFIX}critical_delay.{}", i.params[i.delay_params()[k]].name).into()
            }
        }
    }

    pub fn unit(&self, role: Role) -> &'static str {
        let i = self.info;
        match role {
            Role::Param(k) => i.params[k].unit,
            Role::Solver(s) => s.unit(),
            Role::State(k) | Role::StartOffset(k) => i.states[k].unit,
            Role::Output(k) => i.outputs[k].unit,
            Role::Input(k) => i.inputs[k].unit,
            Role::Stability(StabilityVar::Rightmost) => "1/s",
            Role::Stability(StabilityVar::CriticalDelay(_)) => "s",
        }
    }

    /// The value reference of `solver.method`: 0 in FMI 2.0, which numbers
    /// each type apart; in FMI 3.0, whose value references are unique across
    /// types (sec. 2.4.7), the one after `time`.
    pub fn method_vr(&self, version: Version) -> u32 {
        match version {
            Version::Fmi2 => 0,
            Version::Fmi3 => self.roles.len() as u32 + 1,
        }
    }

    /// The value reference of FMI 3.0's independent variable `time` (s), one
    /// past the Float64 variables of the layout; FMI 2.0 FMUs declare none.
    pub fn time_vr(&self, version: Version) -> Option<u32> {
        match version {
            Version::Fmi2 => None,
            Version::Fmi3 => Some(self.roles.len() as u32),
        }
    }

    /// Names used twice (a model whose output is named like a state, say) cannot become FMUs.
    pub fn duplicate_name(&self) -> Option<Cow<'static, str>> {
        let mut seen = std::collections::HashSet::new();
        seen.insert(Cow::Borrowed(METHOD_NAME));
        seen.insert(Cow::Borrowed(TIME_NAME));
        self.roles.iter().map(|&r| self.name(r)).find(|n| !seen.insert(n.clone()))
    }
}

/// `modelIdentifier` of a model variant: `name` or `name_variant`.
pub fn model_identifier(info: &ModelInfo) -> String {
    if info.variant.is_empty() {
        info.name.to_string()
    } else {
        format!("{}_{}", info.name, info.variant)
    }
}
