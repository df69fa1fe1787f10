//! Enums whose values have names in scene files and on the command line: one `FromStr` and
//! `Display` for all of them, so every front end parses and prints them alike.

use std::fmt;

/// A name that is not one of an enum's values.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownName {
    /// What the names name, for example "form-factor method".
    pub kind: &'static str,
    /// The name given.
    pub name: String,
    /// The names that are accepted, in documentation order.
    pub expected: Vec<&'static str>,
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} '{}': expected one of {}",
            self.kind,
            self.name,
            self.expected.join(", ")
        )
    }
}

impl std::error::Error for UnknownName {}

/// Implements `Display` (the value's `name()`) and `FromStr` (its inverse, with
/// [`UnknownName`] as the error) for an enum with an inherent `ALL` array and `name()`.
#[macro_export]
macro_rules! impl_names {
    ($ty:ty, $kind:literal) => {
        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.pad(self.name())
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = $crate::UnknownName;

            fn from_str(s: &str) -> ::std::result::Result<Self, Self::Err> {
                <$ty>::ALL
                    .into_iter()
                    .find(|v| v.name() == s)
                    .ok_or_else(|| $crate::UnknownName {
                        kind: $kind,
                        name: s.to_owned(),
                        expected: <$ty>::ALL.iter().map(|v| v.name()).collect(),
                    })
            }
        }
    };
}
