//! Which fleet model a scenario's `model` field selects (the models themselves are in
//! `crate::simulate`).

/// Which fleet model `simulate` integrates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ModelKind {
    /// Double integrator per axis (docs/math.md section 1): exactly the certified system.
    #[default]
    Linear,
    /// Unicycle with first-order speed and heading responses (eqs. 30, 33, 48-51).
    Ship,
}

impl ModelKind {
    /// Name used in files and output.
    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::Linear => "linear",
            ModelKind::Ship => "ship",
        }
    }
}
