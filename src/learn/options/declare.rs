//! The one declaration of a learner option. Each entry of [`options_group!`] or
//! [`learner_config!`] yields everything the option is:
//!
//! * the flag of `ftql run` and the key of study files and of Python's keyword arguments (a field
//!   of the options struct, `Option<T>`, its doc comment the `--help` text);
//! * the field of the validated configuration, with its default (`= value`);
//! * its allowed range (`; in Range::…`), checked by the generated `check_ranges` and printed by
//!   `--help` and `ftql defaults` from the generated `ranges`;
//! * its layering (`over`), the list of what was given (`given`) and its resolution onto a
//!   configuration (`apply_to`), field by field.
//!
//! An entry starts with its kind:
//!
//! * `opt name: T = default` — an option and a configuration field, copied across when given;
//! * `pub name: T = default` — a configuration field only (set by the code that resolves other
//!   options, or by another group's option);
//! * `flag name: T` — an option only (resolved by hand into something else: a file into a
//!   table, two bounds into a box).
//!
//! ```
//! use ftql::learn::LearnerConfig;
//! use ftql::learn::options::TabularOptions;
//! let mut t = TabularOptions::default();
//! t.alpha = Some(0.5);
//! assert_eq!(t.given(), ["alpha"]);
//! let mut cfg = LearnerConfig::default();
//! t.apply_to(&mut cfg);
//! assert_eq!((cfg.alpha, cfg.epsilon), (0.5, 0.8)); // epsilon keeps its declared default
//! assert!(LearnerConfig { alpha: 1.5, ..cfg }.check_ranges().is_err());
//! assert!(LearnerConfig::ranges().iter().any(|(name, _)| *name == "alpha"));
//! ```

// `--help`'s headings and parsers (the `cli` feature's).
#[cfg(feature = "cli")]
pub const ENVS: &str = "Environments (--env; a parameter of another environment is refused)";
#[cfg(feature = "cli")]
pub const FT: &str = "Algorithm 2 (--algo ftql, ft-dqn, ft-rainbow)";
#[cfg(feature = "cli")]
pub const DEEP: &str =
    "Deep learners (--algo dqn, double-dqn, dueling-dqn, rainbow, ft-dqn, ft-rainbow)";
#[cfg(feature = "cli")]
pub const RAINBOW: &str = "Rainbow's parts, switches of any deep learner (docs#rainbow)";
#[cfg(feature = "cli")]
pub const PERTURB: &str = "Perturbations, docs#perturbations (--algo ql, ftql; all off by default)";

/// Hidden layer widths (`--net 256,256`; an alias, so that clap reads one comma-separated value).
pub type Widths = Vec<usize>;
/// A list of numbers (`--grid-low -1,-2`; an alias for the same reason).
pub type Floats = Vec<f64>;

#[cfg(feature = "cli")]
pub fn list_arg(s: &str) -> Result<Floats, String> {
    s.split(',')
        .map(|t| {
            t.trim().parse::<f64>().map_err(|_| {
                format!("'{t}' is not a number (a list is comma-separated, e.g. 0.1,0.2)")
            })
        })
        .collect()
}

/// An options group: the struct of optional fields (a flag and a study-file key each) with its
/// `over` and `given`. Entries as in the [module docs](self); `pub` entries are left out.
#[macro_export]
macro_rules! options_group {
    ($(#[$om:meta])* pub struct $Options:ident; $($entries:tt)*) => {
        $crate::__declare!([] [$(#[$om])* pub struct $Options] $($entries)*);
    };
}

/// A validated configuration and its options group, from one list of entries (the [module
/// docs](self)): the configuration with its `Default` (the declared values), `check_ranges` and
/// `ranges`, and the options group with `apply_to` the configuration.
#[macro_export]
macro_rules! learner_config {
    (
        $(#[$cm:meta])* pub struct $Config:ident;
        $(#[$om:meta])* pub struct $Options:ident;
        $($entries:tt)*
    ) => {
        $crate::__declare!([$(#[$cm])* pub struct $Config] [$(#[$om])* pub struct $Options] $($entries)*);
    };
}

/// The one parse of the entries, for both macros above: the options group, then (when the first
/// bracket names one) the configuration.
#[doc(hidden)]
#[macro_export]
macro_rules! __declare {
    (
        [$($config:tt)*]
        [$(#[$om:meta])* pub struct $Options:ident]
        $(
            $(#[doc = $doc:literal])*
            $kind:ident $name:ident : $ty:ty $(= $default:expr)?
            $(; in $range:expr)?
            $(; arg($($arg:tt)*))?
            $(; serde($($ser:tt)*))?
            ,
        )*
    ) => {
        $crate::__options_struct!(
            [$(#[$om])* pub struct $Options]
            []
            $( $kind $name [$(#[doc = $doc])*] [$($($arg)*)?] ($ty) )*
        );

        impl $Options {
            /// `self` on top of `base`: the options given here win, field by field.
            pub fn over(&self, base: &Self) -> Self {
                #[allow(unused_mut)]
                let mut out = base.clone();
                $( $crate::__unless!(pub $kind {
                    if self.$name.is_some() {
                        out.$name = self.$name.clone();
                    }
                }); )*
                out
            }

            /// The options given, by key (`_` where the flag has `-`), in declaration order.
            pub fn given(&self) -> Vec<&'static str> {
                #[allow(unused_mut)]
                let mut out = Vec::new();
                $( $crate::__unless!(pub $kind {
                    if self.$name.is_some() {
                        out.push(stringify!($name));
                    }
                }); )*
                out
            }
        }

        $crate::__config!(
            [$($config)*] $Options
            $( $kind $name [$(#[doc = $doc])* $(#[serde($($ser)*)])?] ($ty) ($($default)?)
               ($($range)?) )*
        );
    };
}

/// The configuration of [`learner_config!`] (nothing for an [`options_group!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __config {
    ([] $Options:ident $($rest:tt)*) => {};
    (
        [$(#[$cm:meta])* pub struct $Config:ident] $Options:ident
        $( $kind:ident $name:ident [$($doc:tt)*] ($ty:ty) ($($default:expr)?) ($($range:expr)?) )*
    ) => {
        $crate::__config_struct!(
            $Config [$(#[$cm])*]
            [] []
            $( $kind $name [$($doc)*] ($ty) ($($default)?) )*
        );

        impl $Config {
            /// Every declared range, checked in declaration order; the first value outside its
            /// range is the error, named by its flag.
            pub fn check_ranges(&self) -> Result<(), $crate::error::ConfigError> {
                $( $( $crate::__unless!(flag $kind {
                    $crate::error::Range::check(&$range, stringify!($name), self.$name as f64)?;
                }); )? )*
                Ok(())
            }

            /// The declared ranges by key, for `--help` and `ftql defaults`.
            pub fn ranges() -> Vec<(&'static str, $crate::error::Range)> {
                #[allow(unused_mut)]
                let mut out = Vec::new();
                $( $( $crate::__unless!(flag $kind { out.push((stringify!($name), $range)); }); )? )*
                out
            }
        }

        impl $Options {
            /// The options given here written onto `cfg` (the `opt` entries; the `flag` entries
            /// are resolved by hand).
            pub fn apply_to(&self, cfg: &mut $Config) {
                $( $crate::__when!(opt $kind {
                    if let Some(v) = &self.$name {
                        cfg.$name = v.clone();
                    }
                }); )*
                let _ = cfg;
            }
        }
    };
}

/// The tokens unless the entry's kind is the one named first.
#[doc(hidden)]
#[macro_export]
macro_rules! __unless {
    (pub pub $body:block) => {};
    (flag flag $body:block) => {};
    ($skip:ident $kind:ident $body:block) => {
        $body
    };
}

/// The tokens when the entry's kind is the one named first.
#[doc(hidden)]
#[macro_export]
macro_rules! __when {
    (opt opt $body:block) => {
        $body
    };
    ($want:ident $kind:ident $body:block) => {};
}

/// The options struct: every entry but the `pub` ones, each `Option<T>`. A muncher, because a
/// struct's fields cannot come from a macro call one by one.
#[doc(hidden)]
#[macro_export]
macro_rules! __options_struct {
    ([$($head:tt)*] [$($acc:tt)*]) => {
        $($head)* { $($acc)* }
    };
    ([$($head:tt)*] [$($acc:tt)*] pub $name:ident [$($doc:tt)*] [$($arg:tt)*] ($ty:ty) $($rest:tt)*) => {
        $crate::__options_struct!([$($head)*] [$($acc)*] $($rest)*);
    };
    ([$($head:tt)*] [$($acc:tt)*] $kind:ident $name:ident [$($doc:tt)*] [$($arg:tt)*] ($ty:ty) $($rest:tt)*) => {
        $crate::__options_struct!([$($head)*] [$($acc)*
            $($doc)*
            #[serde(default, skip_serializing_if = "Option::is_none")]
            #[cfg_attr(feature = "cli", arg(long, $($arg)*))]
            pub $name: Option<$ty>,
        ] $($rest)*);
    };
}

/// The configuration struct and its `Default`: every entry but the `flag` ones.
#[doc(hidden)]
#[macro_export]
macro_rules! __config_struct {
    ($Config:ident [$($attr:tt)*] [$($acc:tt)*] [$($init:tt)*]) => {
        $($attr)* pub struct $Config { $($acc)* }
        impl Default for $Config {
            fn default() -> Self {
                Self { $($init)* }
            }
        }
    };
    ($Config:ident [$($attr:tt)*] [$($acc:tt)*] [$($init:tt)*] flag $name:ident [$($doc:tt)*] ($ty:ty) ($($d:tt)*) $($rest:tt)*) => {
        $crate::__config_struct!($Config [$($attr)*] [$($acc)*] [$($init)*] $($rest)*);
    };
    ($Config:ident [$($attr:tt)*] [$($acc:tt)*] [$($init:tt)*] $kind:ident $name:ident [$($doc:tt)*] ($ty:ty) ($default:expr) $($rest:tt)*) => {
        $crate::__config_struct!($Config [$($attr)*] [$($acc)* $($doc)* pub $name: $ty,] [$($init)* $name: $default,] $($rest)*);
    };
}
