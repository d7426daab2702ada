//! The declaration of a block's variables: one table, written once by the
//! [`crate::block_variables!`] macro in the block's own file.
//!
//! Everything else that names a variable — value references, start values,
//! get/set dispatch, state serialization, `modelDescription.xml`, the
//! documentation's port table and the GUID — is derived from this table.
//!
//! The types of that table are here; the macros that write it,
//! `block_variables!` and `variable_group!`, are in `macros.rs`.

mod macros;

/// FMI 2.0 `causality` (FMI 2.0.4 standard, section 2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

impl Causality {
    pub const fn xml_name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// FMI 2.0 `variability`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub const fn xml_name(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    pub const fn xml_name(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// The four FMI 2.0 base types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    pub const fn xml_name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// What the declaration says about one variable, apart from its type and
/// where it lives in the block struct. Built by the macro with struct-update
/// syntax over [`VarSpec::DEFAULT`], so a block writes only what differs.
#[derive(Clone, Copy, Debug)]
pub struct VarSpec {
    /// FMI name, lowerCamelCase with dots for groups (`shaft.speed`).
    pub name: &'static str,
    /// Human description; the macro fills it from the field's doc comment.
    pub description: &'static str,
    pub causality: Causality,
    /// `None` means the default for the causality (see [`VarSpec::variability`]).
    pub variability: Option<Variability>,
    /// `None` means the default for causality and variability.
    pub initial: Option<Initial>,
    /// SI unit, declared in `UnitDefinitions` (Real only).
    pub unit: &'static str,
    /// Display unit people think in (rpm, kW, degC), declared with its factor.
    pub display_unit: &'static str,
    pub min: f64,
    pub max: f64,
    /// For a state derivative: the FMI name of the state it is the derivative of.
    pub derivative_of: &'static str,
}

impl VarSpec {
    pub const DEFAULT: VarSpec = VarSpec {
        name: "",
        description: "",
        causality: Causality::Local,
        variability: None,
        initial: None,
        unit: "",
        display_unit: "",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        derivative_of: "",
    };

    /// The variability, with the defaults that make sense for a block:
    /// parameters are `fixed`, everything else of type Real `continuous`,
    /// and non-Real variables are never `continuous` (FMI 2.0 forbids it).
    pub fn variability(&self, ty: VarType) -> Variability {
        match (self.variability, self.causality, ty) {
            (Some(Variability::Continuous), _, t) if t != VarType::Real => Variability::Discrete,
            (Some(v), _, _) => v,
            (None, Causality::Parameter | Causality::CalculatedParameter, _) => Variability::Fixed,
            (None, _, VarType::Real) => Variability::Continuous,
            (None, _, _) => Variability::Discrete,
        }
    }

    /// The `initial` attribute, as FMI 2.0's table of legal combinations
    /// (standard section 2.2.7) makes it. Inputs carry no `initial`.
    pub fn initial(&self) -> Option<Initial> {
        if let Some(i) = self.initial {
            return Some(i);
        }
        match self.causality {
            Causality::Parameter => Some(Initial::Exact),
            Causality::CalculatedParameter => Some(Initial::Calculated),
            Causality::Input => None,
            Causality::Output | Causality::Local => Some(Initial::Calculated),
        }
    }

    /// Whether the XML carries a start value: FMI 2.0 requires one for inputs
    /// and for `initial` exact or approx, and forbids one for calculated.
    pub fn has_start(&self) -> bool {
        self.causality == Causality::Input || matches!(self.initial(), Some(Initial::Exact | Initial::Approx))
    }

    pub fn is_parameter(&self) -> bool {
        self.causality == Causality::Parameter
    }
}

/// A start value, typed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'static str),
}

/// Where a variable lives in the block struct `B`: a pair of plain
/// accessor functions, made by the macro from the field name.
pub enum Field<B> {
    Real(fn(&B) -> &f64, fn(&mut B) -> &mut f64),
    Integer(fn(&B) -> &i32, fn(&mut B) -> &mut i32),
    Boolean(fn(&B) -> &bool, fn(&mut B) -> &mut bool),
    String(fn(&B) -> &String, fn(&mut B) -> &mut String),
}

impl<B> Field<B> {
    pub const fn var_type(&self) -> VarType {
        match self {
            Field::Real(..) => VarType::Real,
            Field::Integer(..) => VarType::Integer,
            Field::Boolean(..) => VarType::Boolean,
            Field::String(..) => VarType::String,
        }
    }
}

/// One declared variable: its spec, its start value, its field, and the
/// Rust names of what it depends on (outputs only: inputs and states).
pub struct Variable<B> {
    pub spec: VarSpec,
    pub start: Start,
    pub field: Field<B>,
    /// Rust field names of the inputs and states an output depends on.
    pub depends_on: &'static [&'static str],
    /// Rust field name (used to resolve `depends_on`).
    pub rust_name: &'static str,
}

/// Implemented by the macro for the block struct: the variable table.
pub trait Variables: Sized + 'static {
    /// Every variable, in value-reference order (value reference = index).
    const VARIABLES: &'static [Variable<Self>];
    /// A block with every variable at its start value.
    fn from_start_values() -> Self;
    /// Writes `value` into the Real input or parameter with value reference
    /// `vr`; does nothing for any other variable. Made by the macro.
    fn set_settable_real(&mut self, vr: usize, value: f64);
    /// The Real field with value reference `vr` (NaN for any other
    /// variable): a jump table made by the macro, for the integrator.
    fn real_field(&self, vr: usize) -> f64;
    /// Writes the Real field with value reference `vr` (nothing for any
    /// other variable), for the integrator.
    fn set_real_field(&mut self, vr: usize, value: f64);
    /// Copies every other Real field (outputs, locals, calculated
    /// parameters) into `reals`, by value reference; true if all of them
    /// are finite.
    fn store_computed_reals(&self, reals: &mut [f64]) -> bool;
}
