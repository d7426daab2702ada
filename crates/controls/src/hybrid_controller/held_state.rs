//! `held_state!`: a controller's state at the last communication point,
//! declared once. The controller's equations work on a plain struct (the
//! state there, and the state they give at a later instant); the FMU must
//! show the same values as local variables, so that they travel with the
//! FMU state and a master can watch them. One declaration makes both: the
//! struct, a variable group of its locals for the block to splice in, and
//! the two methods that move the values between them (`load`, `commit`).

/// Declares a controller's held state once:
///
/// ```ignore
/// held_state! {
///     /// The driver's state at the last communication point.
///     pub struct Driver in crate::hybrid_controller::driver;
///     pub(crate) group driver_state(driver, commit_driver) {
///         /// Integral term of the speed loop at the last communication point
///         #[local(name = "driver.integral", unit = "N")]
///         driver_integral_n: f64 = 0.0,
///     }
/// }
/// ```
///
/// gives `pub struct Driver { pub driver_integral_n: f64 }` (its `Default`
/// the start values), the variable group `driver_state` of the locals
/// (spliced with `use ...::driver_state;`), and on the block
/// `fn driver(&self) -> Driver` and `fn commit_driver(&mut self, &Driver)`.
/// The module path names the struct where the group is used.
macro_rules! held_state {
    (
        $(#[doc = $struct_doc:literal])*
        pub struct $state:ident in $($module:ident)::+;
        $vis:vis group $group:ident($load:ident, $commit:ident) {
            $(
                $(#[doc = $doc:literal])*
                #[local $args:tt]
                $field:ident : $ty:ident = $start:expr
            ),* $(,)?
        }
    ) => {
        $(#[doc = $struct_doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $state {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        impl Default for $state {
            /// The declared start values.
            fn default() -> Self {
                $state { $( $field: $start, )* }
            }
        }

        fmu_runtime::variable_group! {
            $(#[doc = $struct_doc])*
            $vis group $group {
                $( $(#[doc = $doc])* #[local $args] $field: $ty = $start, )*
            }
            impl {
                /// The held state as it was committed at the last communication point.
                #[inline]
                fn $load(&self) -> $($module)::+::$state {
                    $($module)::+::$state { $( $field: self.$field, )* }
                }

                /// Commits the held state: the one place its locals are written.
                #[inline]
                fn $commit(&mut self, state: &$($module)::+::$state) {
                    $( self.$field = state.$field; )*
                }
            }
        }
    };
}

pub(crate) use held_state;
