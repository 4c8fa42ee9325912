//! Errors of the generator: every one names the file, the line and the column.

use std::fmt;

/// What is wrong with a model file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ErrorKind {
    #[error("cannot read the file: {0}")]
    Io(String),
    #[error("the model file is empty")]
    Empty,
    #[error("{0}")]
    Toml(String),
    #[error("syntax error: {0}")]
    Syntax(String),
    #[error("unknown symbol `{0}`{1}")]
    UnknownSymbol(String, String),
    #[error("unknown function `{0}` (known: sqrt, exp, ln, sin, cos, tan, atan, sinh, cosh, tanh, abs, pow)")]
    UnknownFunction(String),
    #[error("function `{name}` takes {expected} argument(s), got {got}")]
    Arity { name: String, expected: usize, got: usize },
    #[error("state `{0}` has no equation `der({0}) = ...`")]
    MissingEquation(String),
    #[error("`der({0})` names something that is not a state")]
    EquationOfNonState(String),
    #[error("duplicate name `{0}` (first declared at line {1})")]
    Duplicate(String, usize),
    #[error("`{0}` is not a state: only states can be delayed, as `x(t - tau)`")]
    DelayOfNonState(String),
    #[error("`{0}` is not a declared delay; declare it under [[delay]] (unit s)")]
    NotADelay(String),
    #[error("a delayed value is written `{0}(t - tau)` with `tau` a declared delay, or a positive combination of declared delays (`{0}(t - 2*tau)`, `{0}(t - tau_s - tau_a)`)")]
    BadDelayArgument(String),
    #[error("{0}")]
    BadDelay(String),
    #[error("derived constants depend on each other in a cycle: {0}")]
    CyclicDerived(String),
    #[error("division by zero in a constant expression")]
    DivisionByZero,
    #[error("the constant expression evaluates to {0}")]
    NonFinite(String),
    #[error("{0} is not finite")]
    NonFiniteValue(String),
    #[error("a derived constant may use parameters and other derived constants only, not `{0}`")]
    DerivedUsesVariable(String),
    #[error("an equilibrium expression may use parameters, derived constants and inputs only, not `{0}`")]
    EquilibriumUsesVariable(String),
    #[error("equation must read `der(state) = expression`")]
    BadEquation,
    #[error("`{0}` is reserved")]
    Reserved(String),
    #[error("invalid name `{0}`: use letters, digits and single underscores, starting with a letter")]
    BadName(String),
    #[error("unknown variant `{0}`")]
    UnknownVariant(String),
    #[error("the model declares no states")]
    NoStates,
    #[error("equilibrium value for unknown state `{0}`")]
    EquilibriumOfNonState(String),
    #[error("no equilibrium value for state `{0}`")]
    MissingEquilibrium(String),
    #[error("`{0}` is not a parameter of the model")]
    UnknownParameter(String),
    #[error("{0}")]
    Range(String),
    /// A random profile used where it cannot be, or declared wrongly.
    #[error("{0}")]
    Profile(String),
    /// A string that XML or a terminal cannot carry, or a unit out of bounds.
    #[error("{0}")]
    BadText(String),
}

/// An error located in a model file.
#[derive(Debug, Clone, PartialEq)]
pub struct GenError {
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub col: usize,
    pub kind: ErrorKind,
}

impl fmt::Display for GenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}: error: {}", self.file, self.line, self.col, self.kind)
    }
}

impl std::error::Error for GenError {}

/// Maps byte offsets of a file to lines and columns.
pub(crate) struct Locator<'a> {
    pub file: &'a str,
    pub text: &'a str,
}

impl Locator<'_> {
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let col = self.text[line_start..offset].chars().count() + 1;
        (line, col)
    }

    pub fn err(&self, offset: usize, kind: ErrorKind) -> GenError {
        let (line, col) = self.line_col(offset);
        GenError { file: self.file.to_string(), line, col, kind }
    }

    pub fn line_of(&self, offset: usize) -> usize {
        self.line_col(offset).0
    }
}
