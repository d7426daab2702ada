//! `block_variables!`, which writes a block's variable table, and
//! `variable_group!`, which declares a run of variables once for several
//! blocks.
//!
//! The two macros and their `__` helpers stay in one file: they are one
//! grammar. `variable_group!` expands into `block_variables!`'s `@munch`
//! arm, and the helpers are only separate (and exported) because a
//! block crate's expansion must reach them through `$crate::`; apart, no
//! piece can be read or changed without the others.

/// Maps a Rust field type to its [`Field`](crate::variables::Field) and
/// [`Start`](crate::variables::Start) variants; used only inside
/// [`crate::block_variables!`].
#[doc(hidden)]
#[macro_export]
macro_rules! __field_of {
    (f64, $f:ident) => {
        $crate::variables::Field::Real(|b| &b.$f, |b| &mut b.$f)
    };
    (i32, $f:ident) => {
        $crate::variables::Field::Integer(|b| &b.$f, |b| &mut b.$f)
    };
    (bool, $f:ident) => {
        $crate::variables::Field::Boolean(|b| &b.$f, |b| &mut b.$f)
    };
    (String, $f:ident) => {
        $crate::variables::Field::String(|b| &b.$f, |b| &mut b.$f)
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __start_of {
    (f64, $v:expr) => {
        $crate::variables::Start::Real($v)
    };
    (i32, $v:expr) => {
        $crate::variables::Start::Integer($v)
    };
    (bool, $v:expr) => {
        $crate::variables::Start::Boolean($v)
    };
    (String, $v:expr) => {
        $crate::variables::Start::String($v)
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __init_of {
    (String, $v:expr) => {
        ::std::string::String::from($v)
    };
    ($t:ident, $v:expr) => {
        $v
    };
}

/// One arm of `set_settable_real`: Real inputs and parameters only.
#[doc(hidden)]
#[macro_export]
macro_rules! __set_real {
    (input, f64, $b:ident . $f:ident = $x:ident if $i:ident == $vr:ident) => {
        if $i == $vr {
            $b.$f = $x;
            return;
        }
    };
    (parameter, f64, $b:ident . $f:ident = $x:ident if $i:ident == $vr:ident) => {
        if $i == $vr {
            $b.$f = $x;
            return;
        }
    };
    ($c:ident, $t:ident, $($rest:tt)*) => {};
}

/// One arm of `real_field` and `set_real_field`: every Real field.
#[doc(hidden)]
#[macro_export]
macro_rules! __any_real {
    (get f64, $b:ident . $f:ident if $i:ident == $vr:ident) => {
        if $i == $vr {
            return $b.$f;
        }
    };
    (set f64, $b:ident . $f:ident = $x:ident if $i:ident == $vr:ident) => {
        if $i == $vr {
            $b.$f = $x;
            return;
        }
    };
    ($op:ident $t:ident, $($rest:tt)*) => {};
}

/// One line of `store_computed_reals`: every Real that is not set by the
/// master, with its finiteness folded into `$ok`.
///
/// Each value is copied on its own, behind a compiler fence (which costs no
/// instruction): the block has just written these fields one 8-byte store
/// at a time, and the compiler would otherwise merge neighbouring copies
/// into 16-byte loads, which a CPU cannot serve from two pending 8-byte
/// stores (a store-forwarding stall; measured at some 10 to 25 ns per step
/// on blocks whose variables sit side by side).
#[doc(hidden)]
#[macro_export]
macro_rules! __store_real {
    (input, $t:ident, $($rest:tt)*) => {};
    (parameter, $t:ident, $($rest:tt)*) => {};
    ($c:ident, f64, $r:ident [$i:expr] = $b:ident . $f:ident, $ok:ident) => {
        let value = $b.$f;
        $r[$i] = value;
        $ok &= value.is_finite();
        ::core::sync::atomic::compiler_fence(::core::sync::atomic::Ordering::SeqCst);
    };
    ($c:ident, $t:ident, $($rest:tt)*) => {};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __causality {
    (parameter) => {
        $crate::variables::Causality::Parameter
    };
    (calculated_parameter) => {
        $crate::variables::Causality::CalculatedParameter
    };
    (input) => {
        $crate::variables::Causality::Input
    };
    (output) => {
        $crate::variables::Causality::Output
    };
    (local) => {
        $crate::variables::Causality::Local
    };
}

/// Declares a block struct and its variable table in one place.
///
/// ```ignore
/// block_variables! {
///     pub struct Lag {
///         #[input(name = "u", unit = "1")]
///         /// Input signal
///         u: f64 = 0.0,
///         #[parameter(name = "timeConstant", unit = "s", min = 1e-9)]
///         /// Time constant
///         time_constant_s: f64 = 1.0,
///         #[output(name = "y", unit = "1")]
///         #[depends(y)]
///         /// Lagged signal (a continuous state)
///         y: f64 = 0.0,
///         #[local(name = "der(y)", unit = "1/s", derivative_of = "y")]
///         /// Its derivative
///         der_y: f64 = 0.0,
///     }
/// }
/// ```
///
/// Each field is written in Rust's order: its doc comment, which becomes
/// the description; an attribute naming its causality (`parameter`,
/// `calculated_parameter`, `input`, `output`, `local`) whose keys are fields
/// of [`VarSpec`](crate::variables::VarSpec); then, for an output,
/// `#[depends(...)]`; the initializer is the start value. Any other order
/// is a `compile_error!` that names the field. `#[depends(...)]` lists, by Rust field name, the inputs and states
/// an output depends on; the names are checked at compile time.
///
/// A doc comment written after the causality does not compile, and the
/// error names the field:
///
/// ```compile_fail
/// fmu_runtime::block_variables! {
///     pub struct Misplaced {
///         #[input(name = "u", unit = "1")]
///         /// Input signal
///         u: f64 = 0.0,
///     }
/// }
/// ```
///
/// A run of variables that several blocks share is declared once with
/// [`crate::variable_group!`] and spliced in with `use group_name;` where
/// it belongs in value-reference order (see that macro). The result is the
/// same struct and table as if the group's fields were written out there.
#[macro_export]
macro_rules! block_variables {
    // The declaration as written: fields and `use group;` lines, in
    // value-reference order. Munched into one flat list of fields, then
    // emitted by the `@emit` arm.
    (
        $(#$struct_meta:tt)*
        $vis:vis struct $name:ident { $($body:tt)* }
    ) => {
        $crate::block_variables! { @munch [[$(#$struct_meta)*] [$vis] $name] [] $($body)* , }
    };

    // All munched: emit the struct and its table.
    (@munch [[$($struct_meta:tt)*] [$vis:vis] $name:ident] [$($fields:tt)*] $(,)*) => {
        $crate::block_variables! { @emit $($struct_meta)* $vis struct $name { $($fields)* } }
    };
    // A stray comma (after a group, or the one the first arm adds).
    (@munch $head:tt $fields:tt , $($rest:tt)*) => {
        $crate::block_variables! { @munch $head $fields $($rest)* }
    };
    // A braced run of fields (a group's slot filled at its use site): flattened.
    (@munch $head:tt $fields:tt { $($inner:tt)* } $($rest:tt)*) => {
        $crate::block_variables! { @munch $head $fields $($inner)* $($rest)* }
    };
    // `use group;`: the group's macro splices its fields here and munches on.
    (@munch $head:tt $fields:tt use $($group:ident)::+ ; $($rest:tt)*) => {
        $($group)::+! { @splice $head $fields {} $($rest)* }
    };
    // `use group { slot: value, ... };`: the same, with the group's slots filled.
    (@munch $head:tt $fields:tt use $($group:ident)::+ { $($slots:tt)* } ; $($rest:tt)*) => {
        $($group)::+! { @splice $head $fields { $($slots)* } $($rest)* }
    };
    // One field, in Rust's order: its doc comment, its causality, then for an
    // output `#[depends(...)]`; moved onto the flat list in the order `@emit`
    // reads. One arm per causality keyword: a keyword token, unlike an `ident`
    // fragment, cannot be mistaken for `doc`, so the doc comments are read in
    // the same step as their field (one expansion per field).
    (@munch $head:tt [$($fields:tt)*]
        $(#[doc = $doc:tt])* #[parameter $args:tt] $(#[depends $deps:tt])? $field:ident : $ty:ident = $start:expr , $($rest:tt)*
    ) => {
        $crate::block_variables! {
            @munch $head [$($fields)* #[parameter $args] $(#[depends $deps])? $(#[doc = $doc])* $field: $ty = $start,] $($rest)*
        }
    };
    (@munch $head:tt [$($fields:tt)*]
        $(#[doc = $doc:tt])* #[calculated_parameter $args:tt] $(#[depends $deps:tt])? $field:ident : $ty:ident = $start:expr , $($rest:tt)*
    ) => {
        $crate::block_variables! {
            @munch $head [$($fields)* #[calculated_parameter $args] $(#[depends $deps])? $(#[doc = $doc])* $field: $ty = $start,] $($rest)*
        }
    };
    (@munch $head:tt [$($fields:tt)*]
        $(#[doc = $doc:tt])* #[input $args:tt] $(#[depends $deps:tt])? $field:ident : $ty:ident = $start:expr , $($rest:tt)*
    ) => {
        $crate::block_variables! {
            @munch $head [$($fields)* #[input $args] $(#[depends $deps])? $(#[doc = $doc])* $field: $ty = $start,] $($rest)*
        }
    };
    (@munch $head:tt [$($fields:tt)*]
        $(#[doc = $doc:tt])* #[output $args:tt] $(#[depends $deps:tt])? $field:ident : $ty:ident = $start:expr , $($rest:tt)*
    ) => {
        $crate::block_variables! {
            @munch $head [$($fields)* #[output $args] $(#[depends $deps])? $(#[doc = $doc])* $field: $ty = $start,] $($rest)*
        }
    };
    (@munch $head:tt [$($fields:tt)*]
        $(#[doc = $doc:tt])* #[local $args:tt] $(#[depends $deps:tt])? $field:ident : $ty:ident = $start:expr , $($rest:tt)*
    ) => {
        $crate::block_variables! {
            @munch $head [$($fields)* #[local $args] $(#[depends $deps])? $(#[doc = $doc])* $field: $ty = $start,] $($rest)*
        }
    };
    // Any other order of a field's attributes.
    (@munch $head:tt $fields:tt $(#$meta:tt)* $field:ident : $ty:ident = $start:expr , $($rest:tt)*) => {
        compile_error!(concat!(
            "block_variables!: field `",
            stringify!($field),
            "`: write its doc comment first, then its causality (`#[input(...)]`, ...), then for an output \
             `#[depends(...)]`; found: ",
            stringify!($(#$meta)*)
        ));
    };
    (@munch $head:tt $fields:tt $($rest:tt)*) => {
        compile_error!(concat!(
            "block_variables!: expected a field (`/// doc #[causality(...)] name: type = start,`) or \
             `use group;` here: ",
            stringify!($($rest)*)
        ));
    };

    (
        @emit
        $(#[$struct_meta:meta])*
        $vis:vis struct $name:ident {
            $(
                #[$causality:ident( $($key:ident = $value:expr),* $(,)? )]
                $(#[depends( $($dep:ident),* $(,)? )])?
                $(#[doc = $doc:literal])*
                $field:ident : $ty:ident = $start:expr
            ),* $(,)?
        }
    ) => {
        $(#[$struct_meta])*
        #[derive(Clone, Debug, PartialEq)]
        $vis struct $name {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        impl $crate::variables::Variables for $name {
            const VARIABLES: &'static [$crate::variables::Variable<Self>] = &[
                $(
                    $crate::variables::Variable {
                        spec: $crate::variables::VarSpec {
                            causality: $crate::__causality!($causality),
                            description: concat!($($doc),*),
                            $($key: $value,)*
                            ..$crate::variables::VarSpec::DEFAULT
                        },
                        start: $crate::__start_of!($ty, $start),
                        field: $crate::__field_of!($ty, $field),
                        depends_on: &[$($(stringify!($dep)),*)?],
                        rust_name: stringify!($field),
                    },
                )*
            ];

            fn from_start_values() -> Self {
                // Compile-time check that every `depends` name is a field.
                #[allow(unused)]
                fn __check_depends(b: &$name) {
                    $($( $( let _ = &b.$dep; )* )?)*
                }
                $name { $( $field: $crate::__init_of!($ty, $start), )* }
            }

            #[inline(always)]
            #[allow(unused_assignments, unused_variables, unused_mut)]
            fn set_settable_real(&mut self, vr: usize, value: f64) {
                // The arms test constants (the compiler folds `i`): a jump table.
                let b = self;
                let mut i = 0usize;
                $( $crate::__set_real!($causality, $ty, b.$field = value if i == vr); i += 1; )*
            }

            #[inline(always)]
            #[allow(unused_assignments, unused_variables, unused_mut)]
            fn real_field(&self, vr: usize) -> f64 {
                let b = self;
                let mut i = 0usize;
                $( $crate::__any_real!(get $ty, b.$field if i == vr); i += 1; )*
                f64::NAN
            }

            #[inline(always)]
            #[allow(unused_assignments, unused_variables, unused_mut)]
            fn set_real_field(&mut self, vr: usize, value: f64) {
                let b = self;
                let mut i = 0usize;
                $( $crate::__any_real!(set $ty, b.$field = value if i == vr); i += 1; )*
            }

            #[inline]
            #[allow(unused_assignments, unused_variables, unused_mut)]
            fn store_computed_reals(&self, reals: &mut [f64]) -> bool {
                let reals: &mut [f64; Self::__COUNT] = reals.try_into().expect("one slot per variable");
                let b = self;
                let mut vr = 0usize;
                let mut finite = true;
                $( $crate::__store_real!($causality, $ty, reals[vr] = b.$field, finite); vr += 1; )*
                finite
            }
        }

        impl $name {
            /// The number of declared variables.
            #[doc(hidden)]
            pub const __COUNT: usize = [$(stringify!($field)),*].len();
        }
    };
}

/// Declares a group of variables once, for several blocks to splice into
/// their [`crate::block_variables!`] declarations with `use name;`: a
/// family's shared ports and parameters (a machine's constants in the
/// machine and in each of its controllers, the bus port of every bus load).
///
/// ```ignore
/// fmu_runtime::variable_group! {
///     /// The string size of every battery.
///     pub(crate) group string_size {
///         #[parameter(name = "cellsSeries", min = 1.0)]
///         /// Units in series
///         cells_series: i32 = 100,
///         #[parameter(name = "cellsParallel", min = 1.0)]
///         /// Parallel paths
///         cells_parallel: i32 = 2,
///     }
///     impl {
///         /// Shared equations over the group's fields, added to every block
///         /// that uses the group.
///         pub(crate) fn cells(&self) -> i32 { self.cells_series * self.cells_parallel }
///     }
/// }
///
/// block_variables! {
///     pub struct Battery {
///         #[input(name = "bus.current", unit = "A")]
///         /// Current drawn
///         current_a: f64 = 0.0,
///         use crate::cell::string_size;
///         // ... the block's own fields
///     }
/// }
/// ```
///
/// The fields are written as in `block_variables!` and become plain fields
/// of each block's struct, at the place of the `use` line in
/// value-reference order, so the XML, the GUID and the generated step-path
/// code are exactly those of the same fields written out. A group may
/// `use` other groups. Its optional `impl { ... }` holds the equations the
/// family shares; they become methods of every block that uses the group,
/// and may call methods the block itself defines. Paths inside a group are
/// resolved where it is used: write them from the crate root (`crate::...`).
///
/// Slots, for what siblings say differently: `group name(slot, ...)` names
/// them, the body writes `$slot` where a value goes (a description
/// literal: `#[doc = $loss_doc]`; or a braced run of fields, spliced
/// whole), and a block fills each one: `use name { slot: value, ... };`.
#[macro_export]
macro_rules! variable_group {
    (
        $(#[$doc:meta])*
        $vis:vis group $name:ident $( ( $($slot:ident),* $(,)? ) )? { $($body:tt)* }
        $( impl { $($methods:tt)* } )?
    ) => {
        $crate::variable_group! {
            @define ($) [$(#[$doc])*] [$vis] $name [$($($slot)*)?] { $($body)* } [$($($methods)*)?]
        }
    };
    // `$d` is a `$` token, so that the group's own macro can have metavariables.
    (@define ($d:tt) [$($doc:tt)*] [$vis:vis] $name:ident [$($slot:ident)*] { $($body:tt)* } [$($methods:tt)*]) => {
        $($doc)*
        macro_rules! $name {
            (@splice [$d attrs:tt $d vis:tt $d block:ident] $d fields:tt
                { $($slot : $d $slot:tt),* $d(,)? } $d($d rest:tt)*) => {
                impl $d block { $($methods)* }
                $crate::block_variables! { @munch [$d attrs $d vis $d block] $d fields $($body)* , $d($d rest)* }
            };
        }
        #[allow(unused_imports)]
        $vis use $name;
    };
}
