//! Which criterion a run uses (`--criterion`), parsed once at the edge (the way ripgrep's
//! `Mode` is): a registered criterion by its spec, the ladder, or none at all.

use std::fmt;
use std::str::FromStr;

use super::ladder::BEST;
use crate::report::sweep::MARGIN_ONLY;

/// The `--criterion` choice.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CriterionChoice {
    /// One registered criterion by its spec (`eq66`, `bessel-legendre:3`); the registry resolves
    /// it (and names the accepted ones when it cannot).
    Spec(String),
    /// The ladder of criteria for the delay class (`best`, [`super::ladder`]).
    Best,
    /// No criterion, the exact margin only (`none`; `sweep` accepts it, `certify` does not).
    MarginOnly,
}

impl CriterionChoice {
    /// The spec of a single criterion, None for the ladder and for none.
    pub fn spec(&self) -> Option<&str> {
        match self {
            CriterionChoice::Spec(s) => Some(s),
            _ => None,
        }
    }
}

impl Default for CriterionChoice {
    /// The paper's eq. 66.
    fn default() -> CriterionChoice {
        CriterionChoice::Spec("eq66".into())
    }
}

impl FromStr for CriterionChoice {
    type Err = std::convert::Infallible;

    /// `best`, `none` or a spec (checked later, against the registry).
    fn from_str(s: &str) -> Result<CriterionChoice, Self::Err> {
        Ok(match s {
            BEST => CriterionChoice::Best,
            MARGIN_ONLY => CriterionChoice::MarginOnly,
            spec => CriterionChoice::Spec(spec.to_string()),
        })
    }
}

impl From<&str> for CriterionChoice {
    fn from(s: &str) -> CriterionChoice {
        match s.parse() {
            Ok(c) => c,
            Err(never) => match never {},
        }
    }
}

impl fmt::Display for CriterionChoice {
    /// As written on the command line and in reports.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CriterionChoice::Spec(s) => f.write_str(s),
            CriterionChoice::Best => f.write_str(BEST),
            CriterionChoice::MarginOnly => f.write_str(MARGIN_ONLY),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_each_choice() {
        for (s, c) in [
            ("best", CriterionChoice::Best),
            ("none", CriterionChoice::MarginOnly),
            ("eq66", CriterionChoice::Spec("eq66".into())),
            (
                "bessel-legendre:3",
                CriterionChoice::Spec("bessel-legendre:3".into()),
            ),
        ] {
            assert_eq!(CriterionChoice::from(s), c);
            assert_eq!(c.to_string(), s);
        }
        assert_eq!(CriterionChoice::default().spec(), Some("eq66"));
    }
}
