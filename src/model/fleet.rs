//! Building and validating a [`Fleet`] (math.md sections 1 and 3): the adjacency must be a
//! finite, nonnegative, square matrix with zero diagonal; the gains of eq. 47 must be positive;
//! the graph must contain a directed spanning tree; and when any ship is pinned, every ship
//! must be reached from a pinned ship (otherwise `L + B` is singular and the formation cannot
//! reach the reference velocity). The file loader and the CLI gain overrides share these checks.

use faer::Mat;

use super::graph::{self, name_list};
use super::{Fleet, ModelError};

/// Largest fleet accepted. Dense `n x n` matrices are used throughout (E and F are
/// `(2n - 1) x (2n - 1)`), so 5,000 ships already means 100M-entry matrices; larger inputs are
/// refused before anything is allocated.
pub const MAX_SHIPS: usize = 5000;

/// Where each checked quantity came from, for error messages (JSON paths or CLI flags).
#[derive(Clone, Debug)]
pub struct FleetFields {
    /// The file (or `<in-memory>`).
    pub path: String,
    /// Field of the graph (`graph.adjacency`, `graph.laplacian`, `graph.edges`).
    pub graph: String,
    /// Field of eta1 (`controller.eta1` or `--eta1`).
    pub eta1: String,
    /// Field of eta2.
    pub eta2: String,
    /// Field of the pinning gains.
    pub pinning: String,
}

impl FleetFields {
    /// Field names of a topology file whose graph is given as `graph.<form>`.
    pub fn file(path: &str, form: &str) -> FleetFields {
        FleetFields {
            path: path.to_string(),
            graph: format!("graph.{form}"),
            eta1: "controller.eta1".into(),
            eta2: "controller.eta2".into(),
            pinning: "controller.pinning".into(),
        }
    }
}

/// `ship a is` / `ships a, b are`, for messages.
fn ships_are(names: &[String], ships: &[usize]) -> String {
    format!(
        "{} {}",
        ships_list(names, ships),
        if ships.len() == 1 { "is" } else { "are" }
    )
}

/// `ship a` / `ships a, b` (at most 20 names shown), for messages.
fn ships_list(names: &[String], ships: &[usize]) -> String {
    format!(
        "{} {}",
        if ships.len() == 1 { "ship" } else { "ships" },
        name_list(names, ships)
    )
}

/// Default ship names `ship1..shipN`.
pub fn default_names(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("ship{i}")).collect()
}

fn check_gain(fields: &FleetFields, field: &str, value: f64) -> Result<(), ModelError> {
    if !(value.is_finite() && value > 0.0) {
        return Err(ModelError::invalid(
            &fields.path,
            field,
            format!("must be a finite number > 0 (eq. 47 needs a positive coupling gain), got {value}; set a positive gain such as 1.0"),
        ));
    }
    Ok(())
}

/// Validates the parts of a fleet and assembles it. `adjacency` is assumed already checked
/// entry by entry only when `entries_checked` is true (the loader reports entries with their
/// own JSON paths); otherwise squareness, finiteness, signs and the diagonal are checked here.
pub fn build(
    fields: &FleetFields,
    names: Vec<String>,
    adjacency: Mat<f64>,
    eta1: f64,
    eta2: f64,
    pinning: Vec<f64>,
    offsets: Option<Vec<[f64; 2]>>,
) -> Result<Fleet, ModelError> {
    let n = adjacency.nrows();
    let path = fields.path.as_str();
    if adjacency.ncols() != n {
        return Err(ModelError::invalid(
            path,
            &fields.graph,
            format!(
                "is {} x {}, not square; give one row and one column per ship",
                n,
                adjacency.ncols()
            ),
        ));
    }
    if n < 2 {
        return Err(ModelError::invalid(
            path,
            &fields.graph,
            format!("has {n} ship(s); a formation needs at least 2 ships"),
        ));
    }
    if n > MAX_SHIPS {
        return Err(ModelError::invalid(
            path,
            &fields.graph,
            format!("has {n} ships, more than the supported {MAX_SHIPS}; split the fleet"),
        ));
    }
    if names.len() != n {
        return Err(ModelError::invalid(
            path,
            "ships",
            format!(
                "names {} ships but the graph has {n}; give one name per row of the graph",
                names.len()
            ),
        ));
    }
    for i in 0..n {
        for j in 0..n {
            let a = adjacency[(i, j)];
            if a.is_finite() && a >= 0.0 && (i != j || a == 0.0) {
                continue;
            }
            let here = format!("{}[{}][{}]", fields.graph, i, j);
            if !a.is_finite() || a < 0.0 {
                return Err(ModelError::invalid(
                    path,
                    here,
                    format!("weight {a} is not a finite number >= 0; use 0 for no link and a positive weight for a link"),
                ));
            }
            if i == j && a != 0.0 {
                return Err(ModelError::invalid(
                    path,
                    here,
                    format!(
                        "diagonal entry is {a}; a ship does not receive from itself, set it to 0"
                    ),
                ));
            }
        }
    }
    check_gain(fields, &fields.eta1, eta1)?;
    check_gain(fields, &fields.eta2, eta2)?;
    if pinning.len() != n {
        return Err(ModelError::invalid(
            path,
            &fields.pinning,
            format!("has {} gains but the graph has {n} ships; give one number for all ships or one per ship", pinning.len()),
        ));
    }
    for (i, &b) in pinning.iter().enumerate() {
        if !(b.is_finite() && b >= 0.0) {
            return Err(ModelError::invalid(
                path,
                format!("{}[{i}]", fields.pinning),
                format!(
                    "pinning gain of ship {} is {b}; it must be a finite number >= 0",
                    names[i]
                ),
            ));
        }
    }
    if let Some(off) = &offsets {
        if off.len() != n {
            return Err(ModelError::invalid(
                path,
                "formation.offsets",
                format!(
                    "has {} points but the graph has {n} ships; give one [x, y] per ship",
                    off.len()
                ),
            ));
        }
    }
    let trees = graph::spanning_trees(&adjacency);
    if trees.roots.is_empty() {
        let groups: Vec<String> = trees
            .source_groups
            .iter()
            .take(10)
            .map(|g| format!("{{{}}}", name_list(&names, g)))
            .collect();
        return Err(ModelError::invalid(
            path,
            &fields.graph,
            format!(
                "has no directed spanning tree, so the ships cannot agree on a formation: {} groups of ships hear nobody outside their group ({}{}); {} not reached from {}; add links so that one ship's information reaches every ship",
                trees.source_groups.len(),
                groups.join(", "),
                if trees.source_groups.len() > 10 { ", ..." } else { "" },
                ships_are(&names, &trees.unreached),
                names[trees.best_root],
            ),
        ));
    }
    let pinned: Vec<usize> = (0..n).filter(|&i| pinning[i] > 0.0).collect();
    if !pinned.is_empty() {
        let seen = graph::reached_from(&adjacency, &pinned);
        let lost: Vec<usize> = (0..n).filter(|&i| !seen[i]).collect();
        if !lost.is_empty() {
            let roots = name_list(&names, &trees.roots);
            return Err(ModelError::invalid(
                path,
                &fields.pinning,
                format!(
                    "{} cannot receive the reference velocity: no pinned ship ({}) reaches them, so L + B is singular; pin one of the spanning-tree roots ({roots}) or set pinning to 0 for all ships",
                    ships_list(&names, &lost),
                    name_list(&names, &pinned),
                ),
            ));
        }
    }
    let laplacian = graph::laplacian(&adjacency);
    Ok(Fleet {
        names,
        adjacency,
        laplacian,
        eta1,
        eta2,
        pinning,
        offsets,
    })
}

impl Fleet {
    /// Builds a fleet from an adjacency matrix in code (names `ship1..shipN`, no offsets),
    /// validating it as the file loader does. Errors name the path `<in-memory>`.
    pub fn from_adjacency(
        adjacency: Mat<f64>,
        eta1: f64,
        eta2: f64,
        pinning: Vec<f64>,
    ) -> Result<Fleet, ModelError> {
        let fields = FleetFields::file("<in-memory>", "adjacency");
        let names = default_names(adjacency.nrows());
        build(&fields, names, adjacency, eta1, eta2, pinning, None)
    }

    /// The same fleet with some gains replaced (the CLI's `--eta1`, `--eta2`, `--pinning`),
    /// re-validated; errors name the flag. A one-element `pinning` applies to every ship.
    pub fn with_gains(
        &self,
        eta1: Option<f64>,
        eta2: Option<f64>,
        pinning: Option<Vec<f64>>,
    ) -> Result<Fleet, ModelError> {
        let fields = FleetFields {
            path: "command line".into(),
            graph: "graph".into(),
            eta1: "--eta1".into(),
            eta2: "--eta2".into(),
            pinning: "--pinning".into(),
        };
        let n = self.len();
        let pinning = match pinning {
            Some(p) if p.len() == 1 => vec![p[0]; n],
            Some(p) => p,
            None => self.pinning.clone(),
        };
        build(
            &fields,
            self.names.clone(),
            self.adjacency.clone(),
            eta1.unwrap_or(self.eta1),
            eta2.unwrap_or(self.eta2),
            pinning,
            self.offsets.clone(),
        )
    }

    /// In-degrees `d_i = sum_j a_ij`.
    pub fn in_degrees(&self) -> Vec<f64> {
        graph::in_degrees(&self.adjacency)
    }
}
