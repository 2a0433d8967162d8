//! `delaycert inspect`: shows what was read from a topology file, so that a control engineer
//! can check it was read as meant before trusting a certificate: ships, links, in-degrees,
//! pinning, Laplacian eigenvalues, spanning-tree roots, formation consistency, the closed-loop
//! formulation and state dimension, and whether `E + F` is Hurwitz (stable at tau = 0).
//!
//! It also shows the structure the exact computations use (docs/math.md section 4a): the
//! strongly connected components of the graph in topological order (ships, size, pinned alike
//! or not, sink or not) and the blocks they split into, from [`delaycert::structure`]; and the
//! one delay-free decision of [`delaycert::spectral::stability`] (inconclusive: exit 3).
//!
//! For `--formulation paper` (the paper's literal eq. 54) it explains why `E + F` is singular
//! there and eq. 66 infeasible at every delay (docs/math.md section 2).

use std::fmt::Write as _;
use std::process::ExitCode;

use serde_json::{json, Value};

use super::CliError;
use delaycert::model::graph::{self, name_list};
use delaycert::model::scenario::ReferenceKind;
use delaycert::model::topology::{
    format_number, load_detailed, FormationSource, LoadDetails, LoadOptions,
};
use delaycert::model::{DelaySystem, Fleet, Formulation, Plant, Topology};
use delaycert::spectral::summary::{analyse_plant, SystemAnalysis};
use delaycert::spectral::{DelayFreeStability, SpectralError};
use delaycert::structure::{Factor, FactorKind, Structure};

/// What `inspect` prints on stdout.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InspectFormat {
    /// For a person.
    #[default]
    Text,
    /// Only JSON on stdout; diagnostics on stderr.
    Json,
}

/// Which closed-loop coordinates to show.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InspectFormulation {
    /// Disagreement coordinates (2n - 1 states pinned, 2n - 2 unpinned): what is certified.
    #[default]
    Reduced,
    /// The paper's literal eq. 54 (2n states; E + F singular).
    Paper,
}

/// Arguments of `delaycert inspect`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Exit codes: 0 the file was read and stability at delay 0 decided (stable or not), \
2 bad input or usage, 3 stability at delay 0 undecidable, or the spectral computations failed \
(two independent computations disagree, no convergence, a block too large for the general \
method)."
)]
pub struct InspectArgs {
    /// Input file.
    pub file: String,
    /// Output format (json: only JSON on stdout).
    #[arg(long, value_enum, default_value_t = InspectFormat::Text)]
    pub format: InspectFormat,
    /// Closed-loop coordinates.
    #[arg(long, value_enum, default_value_t = InspectFormulation::Reduced)]
    pub formulation: InspectFormulation,
    /// Accept a `formation.spacing` that no positions reproduce (least-squares positions are used).
    #[arg(long)]
    pub allow_inconsistent_spacing: bool,
    /// Also print E and F (text) or include them (json).
    #[arg(long)]
    pub matrices: bool,
}

/// Widest ship-name column in the text table; longer names overflow it (a format width must fit
/// in 16 bits: a 65,536-byte name used to crash the table).
const NAME_COLUMN_MAX: usize = 40;

/// Ships listed one per line in text output; larger fleets are summarised.
const TEXT_SHIP_ROWS: usize = 30;

/// The explanation shown for the paper formulation.
const PAPER_NOTE: &str = "E + F is singular in the paper's eq. 54 coordinates: L 1 = 0, so translating the whole \
formation is an equilibrium and s = 0 is a characteristic root at every delay. Eq. 66 needs \
(E+F)^T P + P (E+F) < 0, which no P satisfies: it is infeasible at every delay, including tau = 0. \
The default `--formulation reduced` removes that root (positions relative to one ship) and is what certify uses.";

/// Runs `delaycert inspect`.
pub fn run(args: &InspectArgs) -> Result<ExitCode, CliError> {
    let options = LoadOptions {
        allow_inconsistent_spacing: args.allow_inconsistent_spacing,
    };
    let (topology, details) = load_detailed(&args.file, &options)?;
    let formulation = match args.formulation {
        InspectFormulation::Reduced => Formulation::Reduced,
        InspectFormulation::Paper => Formulation::Paper,
    };
    // E and F themselves are only formed for --matrices (dense, 4 N^2 bytes each); the rest
    // comes from the blocks. The call also refuses --formulation paper for a general system.
    let sys = match (&topology.plant, args.matrices) {
        (Plant::Fleet(_), false) => None,
        _ => Some(topology.system(formulation)?),
    };
    let analysis = analyse_plant(&topology, formulation).map_err(|e| {
        CliError::Spectral(SpectralError::Context {
            file: topology.path.clone(),
            source: Box::new(e),
        })
    })?;
    let shape = Shape {
        formulation: analysis.formulation,
        dim: analysis.summary.state_dim,
        matrices: if args.matrices { sys.as_ref() } else { None },
    };
    match args.format {
        InspectFormat::Json => {
            let v = to_json(&topology, &details, &shape, &analysis);
            let text = serde_json::to_string_pretty(&v).map_err(|e| {
                CliError::Usage(format!(
                    "{}: cannot write the result as JSON: {e}",
                    args.file
                ))
            })?;
            outln!("{text}");
        }
        _ => out!("{}", text(&topology, &details, &shape, &analysis)),
    }
    if let FormationSource::Spacing(check) = &details.formation {
        if !check.consistent() {
            eprintln!(
                "warning: {}: formation.spacing is inconsistent (x: RMS {:.3} m, worst {:.3} m; y: RMS {:.3} m, worst {:.3} m); proceeding with the least-squares positions because --allow-inconsistent-spacing was given",
                topology.path, check.x.rms, check.x.worst, check.y.rms, check.y.worst
            );
        }
    }
    if let DelayFreeStability::Inconclusive { reason } = &analysis.delay_free {
        eprintln!(
            "error: {}: stability without delay (tau = 0) could not be decided: {reason}",
            topology.path
        );
        return Ok(ExitCode::from(super::error::EXIT_INCONCLUSIVE));
    }
    Ok(ExitCode::SUCCESS)
}

fn rows(m: &faer::Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// `a`, `a+bi` or `a-bi` with 6 significant digits.
fn complex(re: f64, im: f64) -> String {
    let r = short(re);
    if im == 0.0 {
        r
    } else if im > 0.0 {
        format!("{r}+{}i", short(im))
    } else {
        format!("{r}-{}i", short(-im))
    }
}

fn short(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// The ships each ship receives from.
fn senders(fleet: &Fleet, i: usize) -> Vec<usize> {
    (0..fleet.len())
        .filter(|&j| j != i && fleet.adjacency[(i, j)] > 0.0)
        .collect()
}

fn link_count(fleet: &Fleet) -> usize {
    (0..fleet.len()).map(|i| senders(fleet, i).len()).sum()
}

/// What is shown of the closed loop: its coordinates, size and, with --matrices, E and F.
struct Shape<'a> {
    formulation: Formulation,
    dim: usize,
    matrices: Option<&'a DelaySystem>,
}

fn formulation_line(fleet: &Fleet, sys: &Shape) -> String {
    let n = fleet.len();
    match sys.formulation {
        Formulation::Paper => format!("paper eq. 54, state (p, q): {} = 2n states", sys.dim),
        _ if fleet.is_pinned() => format!(
            "reduced, pinned: state (positions relative to {}, velocity errors): {} = 2n - 1 states",
            fleet.names[0],
            2 * n - 1
        ),
        _ => format!(
            "reduced, unpinned: state (positions and velocities relative to {}): {} = 2n - 2 states",
            fleet.names[0],
            2 * n - 2
        ),
    }
}

/// The name of a reference motion, as in the file.
fn reference_name(kind: ReferenceKind) -> &'static str {
    match kind {
        ReferenceKind::Constant => "constant",
        ReferenceKind::Circle => "circle",
        ReferenceKind::Sine => "sine",
    }
}

/// Components listed one per line in text output.
const TEXT_COMPONENT_ROWS: usize = 20;

/// `6 ships -> 4 components -> 5 modes + the consensus velocity (6 blocks of at most 2 states)`.
fn structure_line(st: &Structure) -> String {
    let count = |k: &dyn Fn(&Factor) -> bool| st.factors.iter().filter(|b| k(b)).count();
    let velocity = count(&|b| matches!(b.kind, FactorKind::Velocity { .. }));
    let full = count(&|b| {
        matches!(
            b.kind,
            FactorKind::Component { .. } | FactorKind::States { .. }
        )
    });
    let modes = st.mode_count();
    let largest = st.factors.iter().map(|b| b.dim()).max().unwrap_or(0);
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    let mut parts = Vec::new();
    if modes > 0 {
        parts.push(plural(modes, "mode"));
    }
    if velocity > 0 {
        parts.push("the consensus velocity".to_string());
    }
    if full > 0 && st.ships > 0 {
        parts.push(plural(full, "full component"));
    }
    let head = if st.ships > 0 {
        format!(
            "{} -> {} -> {}",
            plural(st.ships, "ship"),
            plural(st.components.len(), "component"),
            if parts.is_empty() {
                "no state".to_string()
            } else {
                parts.join(" + ")
            }
        )
    } else {
        format!(
            "{} -> {} (strongly connected sets of states)",
            plural(st.states(), "state"),
            plural(st.factors.len(), "block")
        )
    };
    format!(
        "{head}  ({} of at most {})",
        plural(st.factors.len(), "block"),
        plural(largest, "state")
    )
}

fn structure_text(o: &mut String, st: &Structure, fleet: &Fleet) {
    let _ = writeln!(o, "Structure    {}", structure_line(st));
    for c in st.components.iter().take(TEXT_COMPONENT_ROWS) {
        let role = match (c.root, c.sink) {
            (true, true) => "root and sink",
            (true, false) => "root",
            (false, true) => "sink",
            (false, false) => "",
        };
        let pin = match (c.pinned_alike, &c.spectrum.unproven) {
            (Some(b), None) => format!("pinned alike (b = {})", format_number(b)),
            // No proven enclosure: no eigenvalue is listed for it, and it is one whole block.
            (Some(b), Some(why)) => format!(
                "pinned alike (b = {}), eigenvalues not enclosed ({why}): one full block",
                format_number(b)
            ),
            (None, _) => "unequal pinning: one full block".to_string(),
        };
        let _ = writeln!(
            o,
            "  component {:>3}  {:>4} {}  {pin}{}{}  ({})",
            c.index + 1,
            c.len(),
            if c.len() == 1 { "ship " } else { "ships" },
            if role.is_empty() { "" } else { ", " },
            role,
            abbreviated(&fleet.names, &c.ships)
        );
    }
    if st.components.len() > TEXT_COMPONENT_ROWS {
        let _ = writeln!(
            o,
            "  ... {} more components (use --format json for all)",
            st.components.len() - TEXT_COMPONENT_ROWS
        );
    }
}

fn text(
    topology: &Topology,
    details: &LoadDetails,
    sys: &Shape,
    analysis: &SystemAnalysis,
) -> String {
    let summary = &analysis.summary;
    let mut o = String::new();
    let _ = writeln!(o, "file         {}", topology.path);
    let _ = writeln!(o, "name         {}", topology.name);
    if let Some(d) = &topology.description {
        let _ = writeln!(o, "description  {d}");
    }
    let _ = writeln!(o, "sha256       {}", topology.sha256);
    match &topology.plant {
        Plant::General(_) => {
            let _ = writeln!(
                o,
                "\nGeneral delay system w' = E w + F w(t - tau), {} states",
                sys.dim
            );
        }
        Plant::Fleet(fleet) => {
            fleet_text(&mut o, fleet, details, &summary.laplacian_eigenvalues);
            structure_text(&mut o, &analysis.structure, fleet);
        }
    }
    let _ = writeln!(o, "\nClosed loop");
    if let Plant::Fleet(fleet) = &topology.plant {
        let _ = writeln!(o, "  formulation  {}", formulation_line(fleet, sys));
    } else {
        let _ = writeln!(
            o,
            "  formulation  general: E and F as given, {} states",
            sys.dim
        );
    }
    let _ = writeln!(o, "  E, F         {0} x {0} each", sys.dim);
    if topology_is_general(topology) {
        let _ = writeln!(o, "  structure    {}", structure_line(&analysis.structure));
    }
    let verdict = match &analysis.delay_free {
        DelayFreeStability::Stable { .. } => "Hurwitz: stable without delay",
        DelayFreeStability::Unstable { .. } if sys.formulation == Formulation::Paper => {
            "NOT Hurwitz: eigenvalue 0 from the free translation of the formation (see note)"
        }
        DelayFreeStability::Unstable { .. } => "NOT Hurwitz: not stable even without delay",
        DelayFreeStability::Inconclusive { .. } => {
            "UNDECIDED: stability without delay could not be decided"
        }
    };
    let abscissa = if summary.spectral_abscissa.is_finite() {
        short(summary.spectral_abscissa)
    } else {
        "not computed".to_string()
    };
    let _ = writeln!(o, "  E + F        {verdict}; spectral abscissa {abscissa}");
    let _ = writeln!(
        o,
        "               decided by {}",
        analysis.delay_free.detail()
    );
    if sys.formulation == Formulation::Paper {
        let _ = writeln!(o, "  note         {PAPER_NOTE}");
    }
    if let Some(r) = topology.required_delay {
        let _ = writeln!(
            o,
            "\nDelay requirement  {} s (delay.required)",
            format_number(r)
        );
    }
    // The scenario (initial states of ships, reference velocity) is about a fleet; `simulate` of
    // a general system takes only --delay and --duration.
    if let Plant::Fleet(_) = &topology.plant {
        let sc = &topology.scenario;
        let _ = writeln!(
            o,
            "Scenario           {} initial states, reference {} at {} m/s, {} s simulated",
            if sc.initial.is_some() {
                "given"
            } else {
                "default"
            },
            reference_name(sc.reference.kind),
            format_number(sc.reference.speed),
            format_number(sc.duration)
        );
    }
    if let Some(m) = sys.matrices {
        for (label, m) in [("E", &m.e), ("F", &m.f)] {
            let _ = writeln!(o, "\n{label} =");
            for i in 0..m.nrows() {
                let r: Vec<String> = (0..m.ncols())
                    .map(|j| format!("{:>8}", short(m[(i, j)])))
                    .collect();
                let _ = writeln!(o, "  {}", r.join(" "));
            }
        }
    }
    o
}

fn topology_is_general(t: &Topology) -> bool {
    matches!(t.plant, Plant::General(_))
}

fn fleet_text(o: &mut String, fleet: &Fleet, details: &LoadDetails, mu: &[[f64; 2]]) {
    let n = fleet.len();
    let form = details.graph_form.map_or("?", |f| f.as_str());
    let _ = writeln!(
        o,
        "\nFleet: {n} ships, graph given as `{form}`, {} directed links (a_ij > 0: ship i receives from ship j)",
        link_count(fleet)
    );
    let width = fleet
        .names
        .iter()
        .map(|s| s.len())
        .max()
        .unwrap_or(4)
        .clamp(4, NAME_COLUMN_MAX);
    let _ = writeln!(
        o,
        "  {:<width$}  in-degree  pinning b_i  receives from (weight)",
        "ship"
    );
    let degrees = fleet.in_degrees();
    for (i, degree) in degrees.iter().enumerate().take(TEXT_SHIP_ROWS) {
        let from: Vec<String> = senders(fleet, i)
            .iter()
            .map(|&j| {
                let w = fleet.adjacency[(i, j)];
                if w == 1.0 {
                    fleet.names[j].clone()
                } else {
                    format!("{} ({})", fleet.names[j], format_number(w))
                }
            })
            .collect();
        let from = if from.is_empty() {
            "nobody".to_string()
        } else {
            from.join(", ")
        };
        let _ = writeln!(
            o,
            "  {:<width$}  {:>9}  {:>11}  {from}",
            fleet.names[i],
            format_number(*degree),
            format_number(fleet.pinning[i])
        );
    }
    if n > TEXT_SHIP_ROWS {
        let _ = writeln!(
            o,
            "  ... {} more ships (use --format json for all)",
            n - TEXT_SHIP_ROWS
        );
    }
    let _ = writeln!(
        o,
        "Controller   eta1 = {} (position coupling), eta2 = {} (velocity coupling)",
        format_number(fleet.eta1),
        format_number(fleet.eta2)
    );
    let trees = graph::spanning_trees(&fleet.adjacency);
    let roots = abbreviated(&fleet.names, &trees.roots);
    let _ = writeln!(
        o,
        "Spanning tree  yes; roots (each reaches every ship): {roots}"
    );
    let pinned: Vec<usize> = (0..n).filter(|&i| fleet.pinning[i] > 0.0).collect();
    if pinned.is_empty() {
        let _ = writeln!(o, "Pinning      none: no ship tracks the reference velocity (velocities agree on a common value)");
    } else {
        let _ = writeln!(
            o,
            "Pinning      {} of {n} ships pinned ({}); every ship is reached from a pinned ship, so L + B is nonsingular",
            pinned.len(),
            abbreviated(&fleet.names, &pinned)
        );
    }
    if !mu.is_empty() {
        let shown: Vec<String> = mu.iter().take(40).map(|z| complex(z[0], z[1])).collect();
        let more = if mu.len() > 40 {
            format!(", ... ({} in all)", mu.len())
        } else {
            String::new()
        };
        let _ = writeln!(o, "Laplacian eigenvalues  {}{more}", shown.join(", "));
    }
    match &details.formation {
        FormationSource::None => {
            let _ = writeln!(
                o,
                "Formation    none given (certify does not need it; simulate uses zero offsets)"
            );
        }
        FormationSource::Offsets => {
            let _ = writeln!(o, "Formation    offsets (consistent by construction)");
        }
        FormationSource::Spacing(check) => {
            if check.consistent() {
                let _ = writeln!(
                    o,
                    "Formation    spacing matrices, consistent: reproduced by positions within {:.1e} m (worst residual x {:.1e} m, y {:.1e} m)",
                    check.tolerance, check.x.worst, check.y.worst
                );
            } else {
                let _ = writeln!(
                    o,
                    "Formation    spacing matrices, INCONSISTENT (accepted by --allow-inconsistent-spacing): x RMS {:.3} m, worst {:.3} m; y RMS {:.3} m, worst {:.3} m. The controller settles with a permanent formation error of this size at any delay; the least-squares positions are used as offsets",
                    check.x.rms, check.x.worst, check.y.rms, check.y.worst
                );
            }
        }
    }
    if let Some(off) = &fleet.offsets {
        let pts: Vec<String> = off
            .iter()
            .take(TEXT_SHIP_ROWS)
            .map(|p| format!("[{}, {}]", short(p[0]), short(p[1])))
            .collect();
        let _ = writeln!(
            o,
            "  offsets (m) {}{}",
            pts.join(" "),
            if n > TEXT_SHIP_ROWS { " ..." } else { "" }
        );
    }
}

fn abbreviated(names: &[String], ships: &[usize]) -> String {
    if ships.len() <= 12 {
        name_list(names, ships)
    } else {
        format!(
            "{}, ... ({} ships)",
            name_list(names, &ships[..12]),
            ships.len()
        )
    }
}

/// The `structure` object of `inspect --format json`.
fn structure_json(st: &Structure, names: &[String]) -> Value {
    let ship_names =
        |ships: &[usize]| -> Vec<&str> { ships.iter().map(|&i| names[i].as_str()).collect() };
    let components: Vec<Value> = st
        .components
        .iter()
        .map(|c| {
            json!({
                "index": c.index + 1,
                "ships": ship_names(&c.ships),
                "size": c.len(),
                "root": c.root,
                "sink": c.sink,
                "pinned_alike": c.pinned_alike.is_some(),
                "pinning": c.pinned_alike,
                "symmetric": c.is_symmetric(),
                "upstream": c.upstream.iter().map(|u| u + 1).collect::<Vec<_>>(),
                "eigenvalue_method": c.spectrum.method.as_str(),
                "eigenvalues_not_enclosed": c.spectrum.unproven,
            })
        })
        .collect();
    let blocks: Vec<Value> = st
        .factors
        .iter()
        .map(|b| {
            let (kind, mu, pin, error) = match &b.kind {
                FactorKind::Velocity { b } => ("velocity", None, Some(*b), None),
                FactorKind::Mode { mu, b, error } => {
                    ("mode", Some([mu.re, mu.im]), Some(*b), Some(*error))
                }
                FactorKind::Component { .. } => ("component", None, None, None),
                FactorKind::States { .. } => ("states", None, None, None),
            };
            let mut v = json!({
                "index": b.index + 1,
                "component": b.component + 1,
                "kind": kind,
                "states": b.dim(),
                "multiplicity": b.multiplicity,
                "sink": b.sink,
            });
            if let Some(mu) = mu {
                v["mu"] = json!(mu);
                v["mu_error"] = json!(error);
            }
            if let Some(p) = pin {
                v["pinning"] = json!(p);
            }
            if let FactorKind::States { states } = &b.kind {
                v["state_indices"] = json!(states.iter().map(|i| i + 1).collect::<Vec<_>>());
            }
            v
        })
        .collect();
    json!({
        "summary": structure_line(st),
        "ships": st.ships,
        "states": st.states(),
        "modes": st.mode_count(),
        "largest_block": st.factors.iter().map(|b| b.dim()).max().unwrap_or(0),
        "components": components,
        "blocks": blocks,
    })
}

fn to_json(
    topology: &Topology,
    details: &LoadDetails,
    sys: &Shape,
    analysis: &SystemAnalysis,
) -> Value {
    let summary = &analysis.summary;
    let mut v = json!({
        "name": topology.name,
        "description": topology.description,
        "path": topology.path,
        "sha256": topology.sha256,
        "system": summary,
        "delay_required": topology.required_delay,
    });
    let mut notes = Vec::new();
    if sys.formulation == Formulation::Paper {
        notes.push(PAPER_NOTE.to_string());
    }
    if let Plant::Fleet(fleet) = &topology.plant {
        let n = fleet.len();
        let degrees = fleet.in_degrees();
        let ships: Vec<Value> = (0..n)
            .map(|i| {
                json!({
                    "name": fleet.names[i],
                    "in_degree": degrees[i],
                    "pinning": fleet.pinning[i],
                    "receives_from": senders(fleet, i).iter().map(|&j| json!({"ship": fleet.names[j], "weight": fleet.adjacency[(i, j)]})).collect::<Vec<_>>(),
                })
            })
            .collect();
        let trees = graph::spanning_trees(&fleet.adjacency);
        let pinned: Vec<&str> = (0..n)
            .filter(|&i| fleet.pinning[i] > 0.0)
            .map(|i| fleet.names[i].as_str())
            .collect();
        v["graph"] = json!({
            "form": details.graph_form.map(|f| f.as_str()),
            "links": link_count(fleet),
            "ships": ships,
            "spanning_tree_roots": trees.roots.iter().map(|&i| fleet.names[i].as_str()).collect::<Vec<_>>(),
            "pinned": pinned,
            "reference_ship": fleet.names[0],
        });
        v["controller"] = json!({ "eta1": fleet.eta1, "eta2": fleet.eta2 });
        v["formation"] = match &details.formation {
            FormationSource::None => json!({ "source": null, "consistent": true, "offsets": null }),
            FormationSource::Offsets => {
                json!({ "source": "offsets", "consistent": true, "offsets": fleet.offsets })
            }
            FormationSource::Spacing(c) => json!({
                "source": "spacing",
                "consistent": c.consistent(),
                "offsets": fleet.offsets,
                "tolerance": c.tolerance,
                "x": { "rms": c.x.rms, "worst": c.x.worst },
                "y": { "rms": c.y.rms, "worst": c.y.worst },
            }),
        };
    } else {
        v["graph"] = Value::Null;
        v["formation"] = Value::Null;
    }
    if let Some(m) = sys.matrices {
        v["E"] = json!(rows(&m.e));
        v["F"] = json!(rows(&m.f));
    }
    // Eigenvalues of E + F (the delay-free closed loop), as [re, im]; null when a full block
    // is too large to list them.
    v["delay_free_eigenvalues"] = match &analysis.eigenvalues {
        Some(e) => json!(e.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>()),
        None => Value::Null,
    };
    v["delay_free_stability"] = json!(analysis.delay_free);
    let names: Vec<String> = match &topology.plant {
        Plant::Fleet(f) => f.names.clone(),
        Plant::General(_) => Vec::new(),
    };
    v["structure"] = structure_json(&analysis.structure, &names);
    v["notes"] = json!(notes);
    v
}
