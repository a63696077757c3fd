//! The interpreter of the model language: it runs a model's statements in
//! order with the engine and records every intermediate result, proof,
//! snapshot and emission request for the report and the code generator.

use crate::decl::{self, Declared, nfd};
use crate::lang::{ModelError, ModelFile, Spanned, Statement};
use crate::lint;
use crate::units::{self, Dim, Unit};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};
use tethys_derive::{Ctx, Env, Error, Id, Node, Pos, Proof, parse_at};
use unicode_normalization::UnicodeNormalization;

/// How many random points each proof is also checked at.
pub const PROBES: usize = 200;

/// One named result of the derivation.
#[derive(Clone, Debug)]
pub struct Item {
    /// Its name in the model.
    pub name: String,
    /// The statement keyword that made it (`let`, `step`, `function`).
    pub kind: String,
    /// The operation, as written (`substitute(E_θ, R = h²/(f σ))`).
    pub op: String,
    /// The expression, canonically simplified.
    pub expr: Id,
    /// The independent variable it is a function of.
    pub indep: String,
    /// The paper's equation it reads beside.
    pub eq: Option<String>,
    /// The model line.
    pub line: u32,
    /// How long the step took.
    pub time: Duration,
    /// Its unit, where every symbol it reads has one (`J`, `kg m s⁻¹`, `1`).
    pub unit: Option<String>,
}

/// A comparison with the literature.
#[derive(Clone, Debug)]
pub struct ProofRecord {
    /// The derived item.
    pub name: String,
    /// The target as transcribed from the paper.
    pub target_text: String,
    /// The target as an expression (`lhs − rhs`).
    pub target: Id,
    /// The target's top-level terms in the order the paper writes them
    /// (those of the right-hand side negated), for presenting the derived
    /// result in the same order; empty where a term does not parse alone.
    pub target_terms: Vec<Id>,
    /// The equation number.
    pub eq: Option<String>,
    /// The model line.
    pub line: u32,
    /// Whether definitions were expanded before comparing.
    pub expanded: bool,
    /// The outcome.
    pub proof: Proof,
    /// For a failed proof that compared definitions as symbols, whether it
    /// holds with them expanded: the target is then most often right, only
    /// written through a function's body (`F₀ cos(ω t)` for `F`).
    pub holds_expanded: bool,
    /// How long it took.
    pub time: Duration,
}

/// A named group of items that a snapshot guards.
#[derive(Clone, Debug)]
pub struct SnapshotSpec {
    /// The snapshot's name.
    pub name: String,
    /// The items, by name.
    pub items: Vec<String>,
    /// The model line.
    pub line: u32,
}

/// What kind of code to emit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmitKind {
    /// A first-order system `x′ = f(ν, x)`, from equations solved for the
    /// highest derivatives.
    Ode,
    /// Plain functions of the state.
    Function,
    /// A mass-matrix system `M q̈ = F`, solved numerically at run time.
    Mass,
}

/// A request to emit code.
#[derive(Clone, Debug)]
pub struct EmitSpec {
    /// What to emit.
    pub kind: EmitKind,
    /// The Rust module name.
    pub name: String,
    /// The items (equations or functions), by name.
    pub items: Vec<String>,
    /// Their expressions.
    pub exprs: Vec<Id>,
    /// The unknowns the equations are solved for (`θ″`, `φ″`).
    pub unknowns: Vec<Id>,
    /// The state, in order.
    pub state: Vec<Id>,
    /// The independent variable.
    pub indep: String,
    /// The equation label.
    pub eq: Option<String>,
    /// The model line.
    pub line: u32,
    /// Where the module name stands, for errors found while emitting.
    pub pos: Pos,
}

/// The result of running a model.
#[derive(Clone, Debug)]
pub struct Derivation {
    /// The engine context owning every expression.
    pub ctx: Ctx,
    /// The model file.
    pub path: String,
    /// The model's name.
    pub name: String,
    /// Where the model's name stands in its file.
    pub name_pos: Pos,
    /// What the model transcribes.
    pub source: String,
    /// The coordinates.
    pub coords: Vec<String>,
    /// The parameters.
    pub params: Vec<String>,
    /// The values and units declared for coordinates and parameters, by
    /// name; a name declared bare has no entry.
    pub values: BTreeMap<String, Declared>,
    /// Every named result, in order.
    pub items: Vec<Item>,
    /// Every proof, in order.
    pub proofs: Vec<ProofRecord>,
    /// The snapshots.
    pub snapshots: Vec<SnapshotSpec>,
    /// The emissions.
    pub emits: Vec<EmitSpec>,
    /// The total time.
    pub time: Duration,
    /// What the model declares and never reads (`lint::unused`, a private function).
    pub warnings: Vec<crate::lint::Warning>,
}

impl Derivation {
    /// What the model declares for the coordinate or parameter `name`
    /// (however its marks are composed), if it gives a value or unit.
    pub fn declared(&self, name: &str) -> Option<&Declared> {
        self.values.get(&nfd(name))
    }

    /// The item called `name`, however its marks are composed.
    pub fn item(&self, name: &str) -> Option<&Item> {
        let name = nfd(name);
        self.items.iter().find(|i| i.name == name)
    }

    /// Whether every proof holds.
    pub fn all_proved(&self) -> bool {
        self.proofs.iter().all(|p| p.proof.holds())
    }
}

/// Reads and runs the model file at `path`; `display` is how it is named in
/// errors and reports.
pub fn run_file(path: &Path, display: &str) -> Result<Derivation, ModelError> {
    let bytes = std::fs::read(path).map_err(|e| ModelError {
        path: display.into(),
        pos: Pos { line: 1, col: 1 },
        message: format!("cannot read the model file: {e}"),
    })?;
    let src = crate::lang::decode(Path::new(display), bytes)?;
    run_source(display, &src)
}

/// Runs a model given as text.
pub fn run_source(display: &str, src: &str) -> Result<Derivation, ModelError> {
    let file = ModelFile::parse(Path::new(display), src)?;
    let mut r = Runner {
        ctx: Ctx::with_capacity(CTX_RESERVED),
        path: display.to_owned(),
        name: String::new(),
        name_pos: Pos { line: 1, col: 1 },
        declared: BTreeMap::new(),
        source: String::new(),
        indep: "t".into(),
        coords: Vec::new(),
        params: Vec::new(),
        values: BTreeMap::new(),
        dims: units::DimCache::with_capacity(DIMS_RESERVED),
        bindings: BTreeMap::new(),
        binding_indep: BTreeMap::new(),
        items: Vec::new(),
        proofs: Vec::new(),
        snapshots: Vec::new(),
        emits: Vec::new(),
        envs: Vec::new(),
        names: Vec::new(),
        parsed: Default::default(),
        lint: Vec::new(),
    };
    let start = Instant::now();
    for st in &file.statements {
        r.statement(st)?;
    }
    if r.name.is_empty() {
        return Err(r.err(
            Pos { line: 1, col: 1 },
            "found no `model NAME` statement, expected one",
        ));
    }
    let mut known = std::mem::take(&mut r.coords);
    known.push(r.indep.clone());
    let warnings = lint::unused(&file, std::mem::take(&mut r.lint), &known);
    known.pop();
    r.coords = known;
    Ok(Derivation {
        ctx: r.ctx,
        path: r.path,
        name: r.name,
        name_pos: r.name_pos,
        source: r.source,
        coords: r.coords,
        params: r.params,
        values: r.values,
        items: r.items,
        proofs: r.proofs,
        snapshots: r.snapshots,
        emits: r.emits,
        time: start.elapsed(),
        warnings,
    })
}

struct Runner {
    ctx: Ctx,
    path: String,
    name: String,
    name_pos: Pos,
    /// Every declared coordinate, parameter and function: what it is and
    /// the line that declared it, so that a second declaration is an error.
    declared: BTreeMap<String, (&'static str, u32)>,
    source: String,
    indep: String,
    coords: Vec<String>,
    params: Vec<String>,
    values: BTreeMap<String, Declared>,
    /// The dimension of every node checked so far.
    dims: units::DimCache,
    bindings: BTreeMap<String, Id>,
    binding_indep: BTreeMap<String, String>,
    items: Vec<Item>,
    proofs: Vec<ProofRecord>,
    snapshots: Vec<SnapshotSpec>,
    emits: Vec<EmitSpec>,
    /// The parse environment of each independent variable, with the
    /// numbers of coordinates and parameters it was made from: a model
    /// parses hundreds of expressions between two declarations.
    envs: Vec<(usize, usize, Env)>,
    /// Every name declared or bound, decomposed ([`nfd`]), in order.
    names: Vec<String>,
    /// Every expression parsed, by its text and independent variable, with
    /// how many of `names` there were when it was parsed. What a text
    /// parses to depends only on the names it reads, and no name is ever
    /// declared or bound twice; so a text parsed again reads as before
    /// unless it contains a name declared or bound since. A model writes
    /// some texts many times (`R = h²/(f σ)` at each step of the reduction).
    parsed: rustc_hash::FxHashMap<(String, String), (Id, usize)>,
    /// The parameters, functions and `let` bindings, for the warning of
    /// those never read ([`lint::unused`]).
    lint: Vec<lint::Declaration>,
}

/// The nodes whose dimensions a run's cache has room for from the start:
/// about what the paper's model checks.
const DIMS_RESERVED: usize = 4096;

/// The nodes a run's context has room for from the start: about what the
/// paper's model interns.
const CTX_RESERVED: usize = 4096;

/// Rust's strict and reserved keywords (edition 2024): none of them can
/// name a module, so none can name a model or an emitted system.
const RUST_KEYWORDS: &[&str] = &[
    "abstract", "as", "async", "await", "become", "box", "break", "const", "continue", "crate",
    "do", "dyn", "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl",
    "in", "let", "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref",
    "return", "self", "static", "struct", "super", "trait", "true", "try", "type", "typeof",
    "unsafe", "unsized", "use", "virtual", "where", "while", "yield",
];

/// What a name made into a file or module name is for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum NameUse {
    /// A model: its emitted module and the stem of its output files.
    Model,
    /// A snapshot: a file name.
    Snapshot,
    /// An emitted system: a Rust module.
    Emit,
}

impl NameUse {
    fn what(self) -> &'static str {
        match self {
            NameUse::Model => "a model name",
            NameUse::Snapshot => "a snapshot name",
            NameUse::Emit => "a module name",
        }
    }

    fn purpose(self) -> &'static str {
        match self {
            NameUse::Model => "it names the emitted Rust module and the output files",
            NameUse::Snapshot => "it names a file in tests/snapshots",
            NameUse::Emit => "it names a Rust module",
        }
    }
}

/// Whether `s` is a lowercase ASCII identifier: what can name a file on
/// every file system and a Rust module without a lint.
fn lower_ident(s: &str) -> bool {
    s.starts_with(|c: char| c.is_ascii_lowercase())
        && s.chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// Whether `s` is a valid name for a model item.
fn valid_name(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(char::is_alphabetic)
        && s.chars()
            .all(|c| c.is_alphanumeric() || c == '_' || ('\u{300}'..='\u{36f}').contains(&c))
}

/// One `step NAME = OP(ARGS)` being run.
struct Call<'a> {
    st: &'a Statement,
    name: &'a Spanned,
    rhs: &'a Spanned,
    args: &'a [Spanned],
    /// When the step started, for its timing.
    start: Instant,
}

/// What a step gives: an expression to simplify and bind to its name, or
/// nothing more to do (it bound its results itself).
enum Step {
    Value(Id),
    Bound,
}

/// Where the parts of an `emit` statement stand, for its checks' errors.
struct EmitSpans<'a> {
    /// Everything after the `:`.
    rest: &'a Spanned,
    /// The items to emit.
    items: &'a Spanned,
    /// Each unknown after `for`.
    unknowns: &'a [Spanned],
    /// The state list after `state`, and each of its variables.
    state: &'a Spanned,
    states: &'a [Spanned],
}

/// Every step operation: its name, how many arguments it needs at least, and
/// the method that runs it.
type StepFn = fn(&mut Runner, &Call<'_>) -> Result<Step, ModelError>;
const STEPS: &[(&str, usize, StepFn)] = &[
    ("lagrange", 2, Runner::step_lagrange),
    ("partial", 2, Runner::step_partial),
    ("abbreviate", 1, Runner::step_abbreviate),
    ("substitute", 2, Runner::step_substitute),
    ("change", 3, Runner::step_change),
    ("times", 2, Runner::step_times),
    ("solve", 2, Runner::step_solve),
    ("eliminate", 3, Runner::step_eliminate),
    ("simplify", 1, Runner::step_simplify),
    ("expand", 2, Runner::step_expand),
    ("linearise", 2, Runner::step_linearise),
    ("jacobi", 2, Runner::step_jacobi),
    ("dropconst", 2, Runner::step_dropconst),
    ("integrate", 4, Runner::step_integrate),
];

/// An engine error, located at the step's operation.
macro_rules! engine {
    ($this:ident, $at:expr, $e:expr) => {
        $e.map_err(|e| $this.engine_err($at, e))?
    };
}

impl Runner {
    fn err(&self, pos: Pos, message: impl Into<String>) -> ModelError {
        ModelError {
            path: self.path.clone().into(),
            pos,
            message: message.into(),
        }
    }

    fn engine_err(&self, at: Pos, e: Error) -> ModelError {
        match e {
            Error::Parse(p) => {
                let mut message = format!("found {}, expected {}", p.found, p.expected);
                if let Some(name) = p
                    .found
                    .strip_prefix("the unknown name `")
                    .and_then(|r| r.strip_suffix('`'))
                    && let Some(near) =
                        crate::spelling::closest(name, self.names.iter().map(String::as_str))
                {
                    let near: String = near.nfc().collect();
                    message.push_str(&format!("; did you mean `{near}`?"));
                }
                self.err(p.pos, message)
            }
            other => self.err(at, other.to_string()),
        }
    }

    /// The parse environment of `indep`, without the bindings: parsing
    /// lends it those (see [`Runner::expr_in`]) rather than copying them,
    /// since a copy per expression makes a model's run time quadratic in
    /// its number of `let` lines.
    fn env(&self, indep: &str) -> Env {
        let coords: Vec<&str> = self
            .coords
            .iter()
            .map(String::as_str)
            .filter(|c| *c != indep)
            .collect();
        let params: Vec<&str> = self.params.iter().map(String::as_str).collect();
        Env::new(indep, &coords, &params)
    }

    fn expr_in(&mut self, s: &Spanned, indep: &str) -> Result<Id, ModelError> {
        let key = (s.text.clone(), indep.to_owned());
        let now = self.names.len();
        if let Some(&(e, then)) = self.parsed.get(&key)
            && (then == now || self.reads_none(&s.text, then))
        {
            self.parsed.insert(key, (e, now));
            return Ok(e);
        }
        let e = self.parse_in(s, indep)?;
        self.parsed.insert(key, (e, now));
        Ok(e)
    }

    /// Whether `text` contains none of the names declared or bound after
    /// the first `since`: a text without them parses as it did then.
    fn reads_none(&self, text: &str, since: usize) -> bool {
        let text = nfd(text);
        self.names[since..]
            .iter()
            .all(|n| !text.contains(n.as_str()))
    }

    /// [`Runner::expr_in`] parsed.
    fn parse_in(&mut self, s: &Spanned, indep: &str) -> Result<Id, ModelError> {
        let (nc, np) = (self.coords.len(), self.params.len());
        let cached = self
            .envs
            .iter()
            .position(|(c, p, e)| e.indep == indep && (*c, *p) == (nc, np));
        let mut env = match cached {
            Some(i) => self.envs.swap_remove(i).2,
            None => self.env(indep),
        };
        env.bindings = std::mem::take(&mut self.bindings);
        let parsed = parse_at(&mut self.ctx, &env, &s.text, s.pos);
        self.bindings = std::mem::take(&mut env.bindings);
        // Coordinates and parameters are only ever added, so their numbers
        // tell whether an environment is current.
        self.envs.retain(|(c, p, _)| (*c, *p) == (nc, np));
        self.envs.push((nc, np, env));
        parsed.map_err(|e| self.engine_err(s.pos, e))
    }

    fn expr(&mut self, s: &Spanned) -> Result<Id, ModelError> {
        let indep = self.indep.clone();
        self.expr_in(s, &indep)
    }

    fn names(s: &Spanned) -> Vec<String> {
        s.text
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|w| !w.is_empty())
            .map(str::to_owned)
            .collect()
    }

    fn bind(
        &mut self,
        st: &Statement,
        name: &str,
        kind: &str,
        op: &str,
        expr: Id,
        time: Duration,
    ) -> Result<(), ModelError> {
        // Names are kept decomposed, the form the expression parser reads,
        // so that `é` typed precomposed or not names one result.
        let name = &nfd(name);
        if !valid_name(name) {
            return Err(self.err(
                st.body.pos,
                format!("found `{name}`, expected a name for the result"),
            ));
        }
        if self.bindings.contains_key(name) {
            return Err(self.err(
                st.body.pos,
                format!("`{name}` is defined twice; expected a new name"),
            ));
        }
        let unit = self
            .dimension_of(st.body.pos, name, expr)?
            .map(|d| d.symbol());
        self.bindings.insert(name.to_owned(), expr);
        self.names.push(name.to_owned());
        self.binding_indep
            .insert(name.to_owned(), self.indep.clone());
        self.items.push(Item {
            name: name.to_owned(),
            kind: kind.to_owned(),
            op: op.to_owned(),
            expr,
            indep: self.indep.clone(),
            eq: st.eq.clone(),
            line: st.line,
            time,
            unit,
        });
        Ok(())
    }

    /// The declared dimension of a coordinate or parameter; `t` is time.
    fn symbol_dim(&self, n: &Node) -> Option<Dim> {
        let of = |name: &str| -> Option<Dim> {
            match self.values.get(name).and_then(|d| d.unit.as_ref()) {
                Some(u) => Some(u.dim.clone()),
                None if name == "t" && !self.coords.iter().any(|c| c == "t") => Some(Dim::time()),
                None => None,
            }
        };
        match n {
            Node::Param(x) | Node::Var(x) => of(self.ctx.name_str(*x)),
            // An input, a function without a body, in the unit it declares.
            Node::Apply { f, .. } if self.ctx.def(*f).body.is_none() => of(&self.ctx.def(*f).name),
            Node::Coord { name, order, wrt } => {
                let q = of(self.ctx.name_str(*name))?;
                let w = of(self.ctx.name_str(*wrt))?;
                Some(q.div(&w.pow(&tethys_derive::Rational::int(i64::from(*order)))))
            }
            _ => None,
        }
    }

    /// The dimension of `e` from the declared units, or a located error
    /// naming the two dimensions that disagree inside it. A model that
    /// declares no unit is not checked at all.
    fn dimension_of(&mut self, at: Pos, name: &str, e: Id) -> Result<Option<Dim>, ModelError> {
        if !self.values.values().any(|d| d.unit.is_some()) {
            return Ok(None);
        }
        let mut cache = std::mem::take(&mut self.dims);
        let d = loop {
            let d = units::dimension(&self.ctx, e, &|n| self.symbol_dim(n), &mut cache);
            if cache.missing.is_empty() {
                break d;
            }
            // The applications of definitions met for the first time are
            // expanded (once per context), and the check made again.
            for a in std::mem::take(&mut cache.missing) {
                if let Err(err) = self.ctx.expand_definitions(a) {
                    self.dims = cache;
                    return Err(self.engine_err(at, err));
                }
            }
        };
        self.dims = cache;
        d.map_err(|m| {
            self.err(
                at,
                format!("`{name}` is not homogeneous: {}", m.describe(&self.ctx)),
            )
        })
    }

    /// Checks that `e`, the argument `what` of `lagrange`, is an energy
    /// where its dimension is known.
    fn check_energy(&mut self, arg: &Spanned, e: Id) -> Result<(), ModelError> {
        match self.dimension_of(arg.pos, &arg.text, e)? {
            Some(d) if d != Dim::energy() => Err(self.err(
                arg.pos,
                format!(
                    "`{}` is in {d}, expected an energy, {}",
                    arg.text,
                    Dim::energy()
                ),
            )),
            _ => Ok(()),
        }
    }

    /// Checks that `f`, the generalised force of `lagrange` for the
    /// coordinate `c` (`q`), is an energy per unit of `c` where both
    /// dimensions are known: the error then points at the force, where the
    /// equation's own check could only say that its terms disagree.
    fn check_force(&mut self, arg: &Spanned, f: Id, c: &str, q: Id) -> Result<(), ModelError> {
        let (Some(d), Some(dq)) = (
            self.dimension_of(arg.pos, &arg.text, f)?,
            self.dimension_of(arg.pos, c, q)?,
        ) else {
            return Ok(());
        };
        let expected = Dim::energy().div(&dq);
        if d == expected || self.ctx.is_zero(f) {
            return Ok(());
        }
        let why = if dq.is_one() {
            format!("{c} is dimensionless, so its force is an energy")
        } else {
            format!("an energy per unit of {c}, which is in {dq}")
        };
        Err(self.err(
            arg.pos,
            format!(
                "the force `{}` for {c} is in {d}, expected {expected}: {why}",
                arg.text
            ),
        ))
    }

    fn lookup(&self, s: &Spanned) -> Result<Id, ModelError> {
        self.bindings.get(&nfd(&s.text)).copied().ok_or_else(|| {
            self.err(
                s.pos,
                format!(
                    "found `{}`, expected the name of an earlier `let` or `step`",
                    s.text
                ),
            )
        })
    }

    fn statement(&mut self, st: &Statement) -> Result<(), ModelError> {
        let body = &st.body;
        match st.keyword.as_str() {
            "model" => self.model(st)?,
            "source" => self.source = body.text.clone(),
            "independent" => {
                let v = body.text.clone();
                if v != "t" && !self.coords.contains(&v) {
                    return Err(self.err(
                        body.pos,
                        format!("found `{v}`, expected `t` or a coordinate"),
                    ));
                }
                self.indep = v;
            }
            "coordinates" => self.coordinates(st)?,
            "parameters" => self.parameters(st)?,
            "function" => self.function(st)?,
            "let" => {
                let (name, rhs) = body.split_once_top("=").ok_or_else(|| {
                    self.err(body.pos, "found no `=`, expected `let NAME = EXPRESSION`")
                })?;
                let start = Instant::now();
                let e = self.expr(&rhs)?;
                self.bind(st, &name.text, "let", &rhs.text, e, start.elapsed())?;
                self.lint.push(lint::Declaration::new("let binding", &name));
            }
            "step" => {
                let (name, rhs) = body.split_once_top("=").ok_or_else(|| {
                    self.err(
                        body.pos,
                        "found no `=`, expected `step NAME = OPERATION(…)`",
                    )
                })?;
                self.step(st, &name, &rhs)?;
            }
            "prove" => self.prove(st)?,
            "snapshot" => self.snapshot(st)?,
            "emit" => self.emit(st)?,
            other => return Err(self.err(body.pos, format!("unknown statement `{other}`"))),
        }
        Ok(())
    }

    /// `model NAME`: one per file, one lowercase identifier, since the name
    /// becomes a Rust module and the stem of the output files, and without
    /// `__`, which separates it from the snapshot name in a file name.
    fn model(&mut self, st: &Statement) -> Result<(), ModelError> {
        if !self.name.is_empty() {
            return Err(self.err(
                st.body.pos,
                format!(
                    "found a second `model` statement (the first, `{}`, is at {}), expected one per file",
                    self.name, self.name_pos
                ),
            ));
        }
        let name = self.file_name(&st.body, NameUse::Model)?;
        if name.text.contains("__") || name.text.ends_with('_') {
            return Err(self.err(
                name.pos,
                format!(
                    "found `{}`, expected a model name without `__` or a final `_`, since `__` joins it to the snapshot name in a file name",
                    name.text
                ),
            ));
        }
        self.name = name.text;
        self.name_pos = name.pos;
        Ok(())
    }

    /// The one name in `s`, checked to be usable as a file and module name.
    fn file_name(&self, s: &Spanned, usage: NameUse) -> Result<Spanned, ModelError> {
        let what = usage.what();
        let words = s.words();
        let Some(first) = words.first() else {
            return Err(self.err(s.pos, format!("found nothing, expected {what}")));
        };
        if let Some(extra) = words.get(1) {
            return Err(self.err(
                extra.pos,
                format!(
                    "found `{}` after {what} `{}`, expected one name",
                    extra.text, first.text
                ),
            ));
        }
        if !lower_ident(&first.text) {
            return Err(self.err(
                first.pos,
                format!(
                    "found `{}`, expected {what}: a lowercase ASCII identifier (a–z, 0–9 and _, starting with a letter), since {}",
                    first.text,
                    usage.purpose()
                ),
            ));
        }
        if usage != NameUse::Snapshot && RUST_KEYWORDS.contains(&first.text.as_str()) {
            return Err(self.err(
                first.pos,
                format!(
                    "found the Rust keyword `{}`, expected {what} that is not a keyword, since {}",
                    first.text,
                    usage.purpose()
                ),
            ));
        }
        Ok(first.clone())
    }

    /// Records the declaration of a coordinate, parameter or function, which
    /// must be its first: a second one would silently replace the first.
    fn declare(&mut self, name: &Spanned, kind: &'static str, line: u32) -> Result<(), ModelError> {
        if let Some((was, at)) = self.declared.get(&name.text) {
            let message = if *was == "coordinate" && kind == "parameter" {
                format!("`{}` is a coordinate, expected a parameter name", name.text)
            } else {
                format!(
                    "`{}` is already declared as a {was} at line {at}, expected a new name",
                    name.text
                )
            };
            return Err(self.err(name.pos, message));
        }
        self.declared.insert(name.text.clone(), (kind, line));
        self.names.push(nfd(&name.text));
        if kind != "coordinate" {
            self.lint.push(lint::Declaration::new(kind, name));
        }
        Ok(())
    }

    /// `snapshot NAME: ITEM, …`: a new name and distinct earlier results.
    fn snapshot(&mut self, st: &Statement) -> Result<(), ModelError> {
        let body = &st.body;
        let (name, list) = body.split_once_top(":").ok_or_else(|| {
            self.err(
                body.pos,
                "found no `:`, expected `snapshot NAME: ITEM, ITEM`",
            )
        })?;
        let name = self.file_name(&name, NameUse::Snapshot)?;
        if let Some(prev) = self.snapshots.iter().find(|s| s.name == name.text) {
            return Err(self.err(
                name.pos,
                format!(
                    "the snapshot `{}` is already defined at line {}, expected a new name",
                    name.text, prev.line
                ),
            ));
        }
        let items = self.distinct_results(&list, "snapshot")?;
        if items.is_empty() {
            return Err(self.err(
                list.pos,
                "found no items, expected `snapshot NAME: ITEM, ITEM`",
            ));
        }
        self.snapshots.push(SnapshotSpec {
            name: name.text,
            items,
            line: st.line,
        });
        Ok(())
    }

    /// The names in `list`: each an earlier result, none twice.
    fn distinct_results(&self, list: &Spanned, what: &str) -> Result<Vec<String>, ModelError> {
        let mut items: Vec<String> = Vec::new();
        for mut it in list.words() {
            it.text = nfd(&it.text);
            if !self.bindings.contains_key(&it.text) {
                return Err(self.err(
                    it.pos,
                    format!(
                        "found `{}`, expected the name of an earlier result",
                        it.text
                    ),
                ));
            }
            if items.contains(&it.text) {
                return Err(self.err(
                    it.pos,
                    format!(
                        "found `{}` twice in one {what}, expected each item once",
                        it.text
                    ),
                ));
            }
            items.push(it.text);
        }
        Ok(items)
    }

    /// `coordinates q₁ = 0.1 rad, q̇₁ = 0 rad/s, q₂`: each name is a
    /// coordinate, with an optional initial value and unit; a dotted name of
    /// a coordinate with a value gives its initial rate.
    fn coordinates(&mut self, st: &Statement) -> Result<(), ModelError> {
        for e in decl::entries(Path::new(&self.path), &st.body)? {
            if let (Some(q), Some(v)) = (decl::undotted(&e.name), e.value)
                && self.coords.contains(&q)
            {
                let d = self.values.entry(q.clone()).or_insert(Declared {
                    value: None,
                    rate: None,
                    unit: None,
                    pos: e.pos,
                });
                if d.rate.is_some() {
                    return Err(self.err(
                        e.pos,
                        format!("the initial rate of `{q}` is given twice, expected it once"),
                    ));
                }
                d.rate = Some(v);
                continue;
            }
            self.not_derivative(&e)?;
            self.not_time(&e)?;
            self.declare(&e.spanned(), "coordinate", st.line)?;
            self.record_value(&e);
            self.coords.push(e.name);
        }
        Ok(())
    }

    /// Refuses a derivative's name (`θ′`, `θ̇` without a value, `θ̈`) as a
    /// coordinate: it would become a second symbol that no derivative of θ
    /// ever is, and fail far from here (`lagrange` cannot name `E_θ′`).
    fn not_derivative(&self, e: &decl::Entry) -> Result<(), ModelError> {
        let Some((base, order)) = tethys_derive::derivative_base(&e.name) else {
            return Ok(());
        };
        let base: String = base.nfc().collect();
        let how = if self.coords.iter().any(|c| nfd(c) == nfd(&base)) {
            format!(
                "`{base}`'s initial rate is written with a dot and a value after it (`{base}\u{307} = 0 rad/s`)"
            )
        } else {
            format!("declare `{base}` and write its rate with a dot and a value after it")
        };
        Err(self.err(
            e.pos,
            format!(
                "found `{}`, a derivative of order {order} of `{base}`, expected a coordinate's name: {how}; a derivative by another independent variable (θ′ by ν) is a state variable of the system that emits it, and a case file sets its initial value",
                e.name
            ),
        ))
    }

    /// `parameters m = 5000 kg, ρ = 7.5e-4 kg/m, f [m³/s²], e`.
    fn parameters(&mut self, st: &Statement) -> Result<(), ModelError> {
        for e in decl::entries(Path::new(&self.path), &st.body)? {
            self.not_time(&e)?;
            self.declare(&e.spanned(), "parameter", st.line)?;
            self.record_value(&e);
            self.params.push(e.name);
        }
        Ok(())
    }

    /// Refuses `t` as a coordinate or parameter: the model language reads it
    /// as the time wherever it appears (dots and `d/dt` are derivatives by
    /// it), so a symbol of that name could never be written.
    fn not_time(&self, e: &decl::Entry) -> Result<(), ModelError> {
        if e.name == "t" || e.name == self.indep {
            return Err(self.err(
                e.pos,
                format!(
                    "found `{}`, the independent variable, expected a new name (`t` is the time wherever it appears)",
                    e.name
                ),
            ));
        }
        Ok(())
    }

    /// Records the value and unit of a declaration entry, if it has either.
    fn record_value(&mut self, e: &decl::Entry) {
        if e.value.is_some() || e.unit.is_some() {
            self.values.insert(
                e.name.clone(),
                Declared {
                    value: e.value,
                    rate: None,
                    unit: e.unit.clone(),
                    pos: e.pos,
                },
            );
        }
    }

    fn function(&mut self, st: &Statement) -> Result<(), ModelError> {
        let body = &st.body;
        let (head, def) = match body.split_once_top("=") {
            Some((h, d)) => (h, Some(d)),
            None => (body.clone(), None),
        };
        let (name, params, unit): (String, Vec<String>, _) = match head.text.find('(') {
            Some(i) => {
                let close = head
                    .text
                    .rfind(')')
                    .ok_or_else(|| self.err(head.pos, "found no `)`, expected `NAME(PARAMS)`"))?;
                let ps = head.slice(i + 1, close);
                let tail = head.slice(close + 1, head.text.len());
                let unit = self.function_unit(&tail, def.is_some())?;
                (head.text[..i].trim().to_owned(), Self::names(&ps), unit)
            }
            None => (head.text.clone(), Vec::new(), None),
        };
        if !valid_name(&name) {
            return Err(self.err(
                head.pos,
                format!("found `{name}`, expected a function name"),
            ));
        }
        let named = Spanned {
            text: name.clone(),
            pos: head.pos,
        };
        self.declare(&named, "function", st.line)?;
        if self.ctx.find_func(&name).is_some() {
            return Err(self.err(
                head.pos,
                format!("`{name}` is already a function, expected a new name"),
            ));
        }
        for (i, p) in params.iter().enumerate() {
            if params[..i].contains(p) {
                return Err(self.err(
                    head.pos,
                    format!("`{name}` names its argument `{p}` twice, expected distinct arguments"),
                ));
            }
        }
        let body_id = match def {
            Some(d) => {
                // The body is written in the formal parameters only, so that
                // the definition means the same wherever it is applied. No
                // name is the independent variable there: a formal `t` of
                // `ℓ(t) = ℓ₀ (1 + ε cos(Ω t))` must be the parameter that
                // ∂ℓ/∂t differentiates by, or ℓ̇ would expand to zero.
                let mut env = Env::new("\u{0}", &[], &[]);
                env.params = self
                    .params
                    .iter()
                    .cloned()
                    .chain(params.iter().cloned())
                    .collect();
                let e = parse_at(&mut self.ctx, &env, &d.text, d.pos)
                    .map_err(|e| self.engine_err(d.pos, e))?;
                Some(e)
            }
            None => None,
        };
        let ps: Vec<&str> = params.iter().map(String::as_str).collect();
        self.ctx.declare(&name, &ps, body_id);
        if let Some(unit) = unit {
            self.values.insert(
                name,
                Declared {
                    value: None,
                    rate: None,
                    unit: Some(unit),
                    pos: head.pos,
                },
            );
        }
        Ok(())
    }

    /// The unit after the arguments of a function without a body, an input
    /// such as `function F(t) [N]`: nothing else may follow them, so that no
    /// text of a declaration is silently ignored.
    fn function_unit(&self, tail: &Spanned, has_body: bool) -> Result<Option<Unit>, ModelError> {
        if tail.text.is_empty() {
            return Ok(None);
        }
        let inner = tail
            .text
            .strip_prefix('[')
            .and_then(|t| t.strip_suffix(']'))
            .ok_or_else(|| {
                self.err(
                    tail.pos,
                    format!(
                        "found `{}` after the arguments, expected a unit in brackets such as `[N]`, `= BODY` or the end",
                        tail.text
                    ),
                )
            })?;
        if has_body {
            return Err(self.err(
                tail.pos,
                format!(
                    "found the unit `{}` on a function with a body, expected no unit: its dimension is its body's",
                    tail.text
                ),
            ));
        }
        units::parse_unit(inner).map(Some).map_err(|(at, msg)| {
            let pos = Pos {
                line: tail.pos.line,
                col: tail.pos.col + 1 + at as u32,
            };
            self.err(pos, msg)
        })
    }

    fn step(&mut self, st: &Statement, name: &Spanned, rhs: &Spanned) -> Result<(), ModelError> {
        let open = rhs
            .text
            .find('(')
            .ok_or_else(|| self.err(rhs.pos, "found no `(`, expected `OPERATION(ARGUMENTS)`"))?;
        if !rhs.text.ends_with(')') {
            return Err(self.err(
                rhs.pos,
                "found no closing `)`, expected `OPERATION(ARGUMENTS)`",
            ));
        }
        let op = rhs.text[..open].trim().to_owned();
        let args = rhs.slice(open + 1, rhs.text.len() - 1).split_top(',');
        // A step works in the independent variable of its input, whatever
        // the model's current one is; only `change` moves to a new one.
        let saved = self.indep.clone();
        if let Some(i) = args.first().and_then(|a| self.binding_indep.get(&a.text)) {
            self.indep = i.clone();
        }
        let out = self.step_in(st, name, rhs, &op, &args);
        self.indep = saved;
        out
    }

    fn step_in(
        &mut self,
        st: &Statement,
        name: &Spanned,
        rhs: &Spanned,
        op: &str,
        args: &[Spanned],
    ) -> Result<(), ModelError> {
        let Some(&(_, min, run)) = STEPS.iter().find(|(n, _, _)| *n == op) else {
            let names: Vec<&str> = STEPS.iter().map(|(n, _, _)| *n).collect();
            return Err(self.err(
                rhs.pos,
                format!(
                    "found the operation `{op}`, expected one of: {}",
                    names.join(", ")
                ),
            ));
        };
        if args.len() < min {
            return Err(self.err(
                rhs.pos,
                format!(
                    "`{op}` takes at least {min} arguments, found {}",
                    args.len()
                ),
            ));
        }
        let call = Call {
            st,
            name,
            rhs,
            args,
            start: Instant::now(),
        };
        if let Step::Value(result) = run(self, &call)? {
            let s = self
                .ctx
                .simplify(result)
                .map_err(|e| self.engine_err(rhs.pos, e))?;
            self.bind(st, &name.text, "step", &rhs.text, s, call.start.elapsed())?;
        }
        Ok(())
    }

    /// `lagrange(…)`.
    fn step_lagrange(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let st = c.st;
        let name = c.name;
        let args = c.args;
        let start = c.start;
        let at = c.rhs.pos;
        let t = self.expr(&args[0])?;
        let v = self.expr(&args[1])?;
        self.check_energy(&args[0], t)?;
        self.check_energy(&args[1], v)?;
        let mut forces = Vec::new();
        for a in &args[2..] {
            forces.push(self.expr(a)?);
        }
        let coords = self.moving_coords();
        if !forces.is_empty() && forces.len() != coords.len() {
            return Err(self.err(
                at,
                format!(
                    "found {} forces, expected one per coordinate ({})",
                    forces.len(),
                    coords.len()
                ),
            ));
        }
        let names: Vec<_> = coords.iter().map(|c| self.ctx.name(c)).collect();
        let indep = self.ctx.name(&self.indep.clone());
        for ((arg, &f), (c, &q)) in args[2..].iter().zip(&forces).zip(coords.iter().zip(&names)) {
            let q = self.ctx.coord_n(q, 0, indep);
            self.check_force(arg, f, c, q)?;
        }
        let eqs = engine!(
            self,
            at,
            self.ctx.lagrange_equations(t, v, &names, indep, &forces)
        );
        // The equations are formed together; each is timed by its own
        // simplification plus an equal share of forming them all, so
        // that the times add up to the step's.
        let share = start.elapsed() / eqs.len().max(1) as u32;
        for ((c, &q), e) in coords.iter().zip(&names).zip(eqs) {
            let own = Instant::now();
            let s = engine!(self, at, self.ctx.simplify(e));
            let n = format!("{}_{}", name.text, c);
            // The step reads as the engine formed it: (1.5)'s momentum
            // ∂T/∂q̇ while V does not depend on q̇, else ∂(T − V)/∂q̇.
            let qd = self.ctx.coord_n(q, 1, indep);
            let pv = engine!(self, at, self.ctx.diff(v, qd));
            let momentum = if self.ctx.is_zero(pv) {
                "T"
            } else {
                "(T − V)"
            };
            self.bind(
                st,
                &n,
                "step",
                &format!("d/dt ∂{momentum}/∂{c}̇ − ∂(T − V)/∂{c} − Q_{c}"),
                s,
                share + own.elapsed(),
            )?;
        }
        Ok(Step::Bound)
    }

    /// `partial(…)`.
    fn step_partial(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        self.partial(c.st, c.name, &c.args[0], &c.args[1..], c.start)?;
        Ok(Step::Bound)
    }

    /// `abbreviate(…)`.
    fn step_abbreviate(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        self.abbreviate(c.st, c.name, &c.args[0], c.start)?;
        Ok(Step::Bound)
    }

    /// `substitute(…)`.
    fn step_substitute(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let x = self.lookup(&args[0])?;
        let indep = self
            .binding_indep
            .get(&args[0].text)
            .cloned()
            .unwrap_or_else(|| self.indep.clone());
        let mut e = x;
        for a in &args[1..] {
            let (l, r) = a
                .split_once_top("=")
                .ok_or_else(|| self.err(a.pos, "found no `=`, expected `SYMBOL = EXPRESSION`"))?;
            let lhs = self.expr_in(&l, &indep)?;
            let rhs_e = self.expr_in(&r, &indep)?;
            e = match self.ctx.node(lhs).clone() {
                Node::Coord {
                    name: q,
                    order: 0,
                    wrt,
                } => engine!(self, at, self.ctx.subs_coord(e, q, wrt, rhs_e)),
                Node::Num(_) | Node::Add(_) | Node::Mul(_) => {
                    return Err(self.err(
                        l.pos,
                        format!(
                            "found `{}`, expected a symbol or function to replace",
                            l.text
                        ),
                    ));
                }
                _ => engine!(self, at, self.ctx.subs(e, &[(lhs, rhs_e)])),
            };
        }
        Ok(Step::Value(e))
    }

    /// `change(…)`.
    fn step_change(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let x = self.lookup(&args[0])?;
        let new = args[1].text.clone();
        if !self.coords.contains(&new) {
            return Err(self.err(
                args[1].pos,
                format!("found `{new}`, expected a coordinate to become the independent variable"),
            ));
        }
        let rate = self.expr_in(&args[2], &new)?;
        let old = self.ctx.name(&self.indep.clone());
        let nn = self.ctx.name(&new);
        let e = engine!(self, at, self.ctx.change_variable(x, old, nn, rate));
        self.indep = new;
        Ok(Step::Value(e))
    }

    /// `times(…)`.
    fn step_times(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let x = self.lookup(&args[0])?;
        let k = self.expr(&args[1])?;
        Ok(Step::Value(self.ctx.mul(&[x, k])))
    }

    /// `solve(…)`.
    fn step_solve(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let x = self.lookup(&args[0])?;
        let v = self.expr(&args[1])?;
        let (a, b) = engine!(self, at, self.ctx.linear_coefficient(x, v));
        let nb = self.ctx.neg(b);
        Ok(Step::Value(engine!(self, at, self.ctx.div(nb, a))))
    }

    /// `eliminate(…)`.
    fn step_eliminate(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let x = self.lookup(&args[0])?;
        let v = self.expr(&args[1])?;
        let (l, r) = args[2]
            .split_once_top("=")
            .ok_or_else(|| self.err(args[2].pos, "found no `=`, expected `NEW = DEFINITION`"))?;
        let le = self.expr(&l)?;
        let re = self.expr(&r)?;
        let eq = self.ctx.sub(le, re);
        let (a, b) = engine!(self, at, self.ctx.linear_coefficient(eq, v));
        let nb = self.ctx.neg(b);
        let sol = engine!(self, at, self.ctx.div(nb, a));
        Ok(Step::Value(engine!(
            self,
            at,
            self.ctx.subs(x, &[(v, sol)])
        )))
    }

    /// `simplify(…)`.
    fn step_simplify(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        Ok(Step::Value(self.expr(&args[0])?))
    }

    /// `expand(…)`.
    fn step_expand(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let x = self.lookup(&args[0])?;
        let mut fs = Vec::new();
        for a in &args[1..] {
            let f = self.ctx.find_func(&a.text).ok_or_else(|| {
                self.err(
                    a.pos,
                    format!("found `{}`, expected a declared function", a.text),
                )
            })?;
            fs.push(f);
        }
        Ok(Step::Value(engine!(self, at, self.ctx.expand_only(x, &fs))))
    }

    /// `linearise(…)`.
    fn step_linearise(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let x = self.lookup(&args[0])?;
        let mut small = Vec::new();
        for a in &args[1..] {
            small.push(self.expr(a)?);
        }
        Ok(Step::Value(engine!(
            self,
            at,
            self.ctx.linearise(x, &small)
        )))
    }

    /// `jacobi(…)`.
    fn step_jacobi(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let x = self.lookup(&args[0])?;
        let mut qs = Vec::new();
        let coords = self.moving_coords();
        for a in &args[1..] {
            // A name that is no coordinate would add a zero term and leave
            // the integral silently partial. Coordinates are held
            // decomposed, as `nfd` spells them.
            if !coords.contains(&nfd(&a.text)) {
                return Err(self.err(
                    a.pos,
                    format!(
                        "found `{}`, expected a coordinate of the model ({})",
                        a.text,
                        coords.join(", ")
                    ),
                ));
            }
            let q = self.ctx.name(&a.text);
            if qs.contains(&q) {
                return Err(self.err(
                    a.pos,
                    format!(
                        "found the coordinate `{}` twice, expected each once",
                        a.text
                    ),
                ));
            }
            qs.push(q);
        }
        let indep = self.ctx.name(&self.indep.clone());
        Ok(Step::Value(engine!(
            self,
            at,
            self.ctx.jacobi_integral(x, &qs, indep)
        )))
    }

    /// The model's coordinates, those other than the independent variable
    /// (which `change` may have made one of them), as Lagrange's equations
    /// and the Jacobi integral take them: `R, ν, S`.
    fn moving_coords(&self) -> Vec<String> {
        self.coords
            .iter()
            .filter(|c| **c != self.indep)
            .cloned()
            .collect()
    }

    /// `dropconst(…)`.
    fn step_dropconst(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let x = self.lookup(&args[0])?;
        let mut vars = Vec::new();
        for a in &args[1..] {
            vars.push(self.expr(a)?);
        }
        let s = engine!(self, at, self.ctx.simplify(x));
        let terms: Vec<Id> = match self.ctx.node(s) {
            Node::Add(xs) => xs.to_vec(),
            _ => vec![s],
        };
        let kept: Vec<Id> = terms
            .into_iter()
            .filter(|&t| vars.iter().any(|&v| self.ctx.contains(t, v)))
            .collect();
        Ok(Step::Value(self.ctx.add(&kept)))
    }

    /// `integrate(…)`.
    fn step_integrate(&mut self, c: &Call<'_>) -> Result<Step, ModelError> {
        let args = c.args;
        let at = c.rhs.pos;
        let e = self.expr(&args[0])?;
        let v = self.expr(&args[1])?;
        let a = self.expr(&args[2])?;
        let b = self.expr(&args[3])?;
        Ok(Step::Value(engine!(
            self,
            at,
            self.ctx.integrate_poly(e, v, a, b)
        )))
    }

    /// `partial(EXPR, x)`: the partial derivative ∂EXPR/∂x, holding every
    /// other symbol fixed, where `x` is a coordinate, a velocity or
    /// acceleration such as `Ṙ` (its own symbol, as in Lagrange's
    /// equations), a parameter or the independent variable.
    /// `partial(EXPR, x, y, …)` with several symbols binds one result per
    /// symbol, `NAME_x`, `NAME_y`, …, as `lagrange` binds `E_R`, `E_ν`, ….
    fn partial(
        &mut self,
        st: &Statement,
        name: &Spanned,
        of: &Spanned,
        wrt: &[Spanned],
        start: Instant,
    ) -> Result<(), ModelError> {
        let e = self.expr(of)?;
        let mut vars = Vec::with_capacity(wrt.len());
        for a in wrt {
            let v = self.expr(a)?;
            if !self.ctx.is_symbol(v) {
                return Err(self.err(
                    a.pos,
                    format!(
                        "found `{}`, expected a coordinate, velocity, parameter or the independent variable to differentiate by",
                        a.text
                    ),
                ));
            }
            vars.push((a.text.clone(), v));
        }
        let several = vars.len() > 1;
        // Each partial is timed by itself plus an equal share of reading the
        // expression, so that the times add up to the step's.
        let share = start.elapsed() / vars.len().max(1) as u32;
        for (text, v) in vars {
            let own = Instant::now();
            let d = self
                .ctx
                .diff(e, v)
                .and_then(|d| self.ctx.simplify(d))
                .map_err(|err| self.engine_err(of.pos, err))?;
            let (n, op) = if several {
                (
                    format!("{}_{text}", name.text),
                    format!("∂({})/∂{text}", of.text),
                )
            } else {
                (name.text.clone(), format!("partial({}, {text})", of.text))
            };
            self.bind(st, &n, "step", &op, d, share + own.elapsed())?;
        }
        Ok(())
    }

    /// `abbreviate(EXPR)`: NAME stands for EXPR in every later result as one
    /// atom, the function application NAME(x, y, …) of the symbols EXPR
    /// depends on other than parameters (printed as NAME alone when those
    /// are all coordinates). Derivatives of it follow by the chain rule, as
    /// for a declared function; its definition is expanded for code
    /// generation, numeric evaluation and `expanding` proofs. It keeps a
    /// long factor, such as a square root of many terms, from being
    /// multiplied out into every term of the results that contain it.
    fn abbreviate(
        &mut self,
        st: &Statement,
        name: &Spanned,
        of: &Spanned,
        start: Instant,
    ) -> Result<(), ModelError> {
        if self.ctx.find_func(&name.text).is_some() {
            return Err(self.err(
                name.pos,
                format!("`{}` is already a function; expected a new name", name.text),
            ));
        }
        let e = self.expr(of)?;
        let e = self
            .ctx
            .simplify(e)
            .map_err(|err| self.engine_err(of.pos, err))?;
        // Each symbol other than a parameter becomes a formal parameter
        // named as it prints, so that `∂k/∂Ṙ` reads as it should.
        let mut formals: Vec<String> = Vec::new();
        let mut args = Vec::new();
        let mut pairs = Vec::new();
        for a in self.ctx.free_atoms(e) {
            if matches!(self.ctx.node(a), Node::Param(_)) {
                continue;
            }
            let f = tethys_derive::text(&self.ctx, a);
            if formals.contains(&f) || self.params.contains(&f) {
                return Err(self.err(
                    of.pos,
                    format!("found two symbols printed `{f}`, expected distinct ones"),
                ));
            }
            let p = self.ctx.param(&f);
            pairs.push((a, p));
            formals.push(f);
            args.push(a);
        }
        let body = self
            .ctx
            .subs(e, &pairs)
            .map_err(|err| self.engine_err(of.pos, err))?;
        let ps: Vec<&str> = formals.iter().map(String::as_str).collect();
        let f = self.ctx.declare(&name.text, &ps, Some(body));
        let atom = self.ctx.apply(f, &args);
        self.bind(st, &name.text, "step", &of.text, atom, start.elapsed())
    }

    fn prove(&mut self, st: &Statement) -> Result<(), ModelError> {
        let body = &st.body;
        let (name, rest) = body.split_once_top(" is ").ok_or_else(|| {
            self.err(
                body.pos,
                "found no ` is `, expected `prove NAME is LHS = RHS`",
            )
        })?;
        let (rest, expanded) = match rest.text.strip_suffix("expanding") {
            Some(_) => (rest.slice(0, rest.text.len() - "expanding".len()), true),
            None => (rest, false),
        };
        let x = self.lookup(&name)?;
        let indep = self
            .binding_indep
            .get(&name.text)
            .cloned()
            .unwrap_or_else(|| self.indep.clone());
        let start = Instant::now();
        // `LHS = RHS` as printed in the paper means the expression LHS − RHS.
        let target = match rest.split_once_top("=") {
            Some((l, r)) => {
                let le = self.expr_in(&l, &indep)?;
                let re = self.expr_in(&r, &indep)?;
                self.ctx.sub(le, re)
            }
            None => self.expr_in(&rest, &indep)?,
        };
        let target_terms = self.terms_in_order(&rest, &indep);
        let at = rest.pos;
        let (a, b) = if expanded {
            let a = self
                .ctx
                .expand_definitions(x)
                .map_err(|e| self.engine_err(at, e))?;
            let b = self
                .ctx
                .expand_definitions(target)
                .map_err(|e| self.engine_err(at, e))?;
            (a, b)
        } else {
            (x, target)
        };
        let proof = self
            .ctx
            .prove_equal(a, b, PROBES)
            .map_err(|e| self.engine_err(at, e))?;
        let holds_expanded = !expanded && !proof.holds() && self.holds_expanded(x, target, at)?;
        self.proofs.push(ProofRecord {
            name: name.text.clone(),
            target_text: rest.text.clone(),
            target,
            target_terms,
            eq: st.eq.clone(),
            line: st.line,
            expanded,
            proof,
            holds_expanded,
            time: start.elapsed(),
        });
        Ok(())
    }

    /// Whether `x` equals `target` once the bodies of functions and
    /// abbreviations are expanded in both: asked only of a failed proof.
    fn holds_expanded(&mut self, x: Id, target: Id, at: Pos) -> Result<bool, ModelError> {
        let a = engine!(self, at, self.ctx.expand_definitions(x));
        let b = engine!(self, at, self.ctx.expand_definitions(target));
        if (a, b) == (x, target) {
            return Ok(false);
        }
        let proof = engine!(self, at, self.ctx.prove_equal(a, b, PROBES));
        Ok(proof.holds())
    }

    /// The top-level terms of `lhs = rhs` in their written order, those of
    /// `rhs` negated; empty if one of them does not parse on its own (the
    /// whole target parsed, so this only loses the order, never a check).
    fn terms_in_order(&mut self, text: &Spanned, indep: &str) -> Vec<Id> {
        let (l, r) = match text.split_once_top("=") {
            Some((l, r)) => (l, Some(r)),
            None => (text.clone(), None),
        };
        let mut out = Vec::new();
        let sides = [(false, Some(l)), (true, r)];
        for (negate, side) in sides {
            let Some(side) = side else { continue };
            for (minus, t) in side.top_terms() {
                let Ok(e) = self.expr_in(&t, indep) else {
                    return Vec::new();
                };
                out.push(if minus ^ negate { self.ctx.neg(e) } else { e });
            }
        }
        out
    }

    /// `emit KIND NAME: ITEMS [for UNKNOWNS] state STATE`: the results to
    /// emit as a module, checked here so that code generation never meets a
    /// system it cannot build.
    fn emit(&mut self, st: &Statement) -> Result<(), ModelError> {
        let body = &st.body;
        let (head, rest) = body.split_once_top(":").ok_or_else(|| {
            self.err(
                body.pos,
                "found no `:`, expected `emit KIND NAME: ITEMS [for UNKNOWNS] state STATE`",
            )
        })?;
        let (kind, name) = self.emit_head(&head)?;
        let (items_s, state_s) = rest.split_once_top(" state ").ok_or_else(|| {
            self.err(rest.pos, "found no ` state `, expected the state variables")
        })?;
        let (items_s, unknowns_s) = match items_s.split_once_top(" for ") {
            Some((a, b)) => (a, Some(b)),
            None => (items_s, None),
        };
        let items = self.distinct_results(&items_s, "emit")?;
        if items.is_empty() {
            return Err(self.err(items_s.pos, "found no items, expected the results to emit"));
        }
        let mut exprs = Vec::new();
        let mut indep = self.indep.clone();
        for it in &items {
            exprs.push(self.bindings[it]);
            if let Some(i) = self.binding_indep.get(it) {
                indep = i.clone();
            }
        }
        let unknown_spans = match (&unknowns_s, kind) {
            (Some(u), EmitKind::Function) => {
                return Err(self.err(
                    u.pos,
                    format!(
                        "found the unknowns `{}` in `emit function`, expected unknowns after `for` in an ode or mass system only",
                        u.text
                    ),
                ));
            }
            (Some(u), _) => u.split_top(','),
            (None, _) => Vec::new(),
        };
        let unknowns = self.distinct_symbols(&unknown_spans, &indep, "unknown")?;
        let state_spans = state_s.split_top(',');
        let state = self.distinct_symbols(&state_spans, &indep, "state variable")?;
        let spec = EmitSpec {
            kind,
            name: name.text,
            items,
            exprs,
            unknowns,
            state,
            indep,
            eq: st.eq.clone(),
            line: st.line,
            pos: name.pos,
        };
        let spans = EmitSpans {
            rest: &rest,
            items: &items_s,
            unknowns: &unknown_spans,
            state: &state_s,
            states: &state_spans,
        };
        self.check_emit(&spec, &spans)?;
        self.emits.push(spec);
        Ok(())
    }

    /// `KIND NAME` of an `emit`: a known kind and a new module name.
    fn emit_head(&self, head: &Spanned) -> Result<(EmitKind, Spanned), ModelError> {
        let hw = head.words();
        let [kind_s, name_s @ ..] = hw.as_slice() else {
            return Err(self.err(
                head.pos,
                "expected `KIND NAME`, with KIND one of ode, function, mass",
            ));
        };
        let kind = match kind_s.text.as_str() {
            "ode" => EmitKind::Ode,
            "function" => EmitKind::Function,
            "mass" => EmitKind::Mass,
            other => {
                return Err(self.err(
                    kind_s.pos,
                    format!("found `{other}`, expected ode, function or mass"),
                ));
            }
        };
        if name_s.is_empty() {
            return Err(self.err(
                head.pos,
                format!("found `{}` alone, expected `KIND NAME`", kind_s.text),
            ));
        }
        let name_text = head.slice(kind_s.text.len(), head.text.len());
        let name = self.file_name(&name_text, NameUse::Emit)?;
        if let Some(prev) = self.emits.iter().find(|e| e.name == name.text) {
            return Err(self.err(
                name.pos,
                format!(
                    "the module `{}` is already emitted at line {}, expected a new module name",
                    name.text, prev.line
                ),
            ));
        }
        Ok((kind, name))
    }

    /// The checks of each kind of system: as many unknowns as equations,
    /// and a state and unknowns the integrator can take.
    fn check_emit(&mut self, e: &EmitSpec, at: &EmitSpans<'_>) -> Result<(), ModelError> {
        if e.kind != EmitKind::Function && e.unknowns.len() != e.exprs.len() {
            return Err(self.err(
                at.rest.pos,
                format!(
                    "found {} equations and {} unknowns, expected as many of each",
                    e.exprs.len(),
                    e.unknowns.len()
                ),
            ));
        }
        match e.kind {
            EmitKind::Ode => self.check_ode_state(
                &e.items,
                &e.unknowns,
                at.unknowns,
                &e.state,
                at.states,
                &e.indep,
            ),
            EmitKind::Mass => {
                self.check_mass_unknowns(&e.unknowns, at.unknowns)?;
                self.check_mass_state(&e.unknowns, &e.state, at.state, &e.indep)?;
                self.check_mass_system(&e.items, &e.exprs, &e.unknowns, &e.state, at.items.pos)
            }
            EmitKind::Function => Ok(()),
        }
    }

    /// The state variables or unknowns of an `emit`: each a coordinate or a
    /// derivative of one along `indep`, none twice.
    fn distinct_symbols(
        &mut self,
        spans: &[Spanned],
        indep: &str,
        what: &str,
    ) -> Result<Vec<Id>, ModelError> {
        let mut out = Vec::with_capacity(spans.len());
        for a in spans {
            let x = self.expr_in(a, indep)?;
            if !matches!(self.ctx.node(x), Node::Coord { .. }) {
                return Err(self.err(
                    a.pos,
                    format!(
                        "found `{}`, expected a coordinate or one of its derivatives as a {what}",
                        a.text
                    ),
                ));
            }
            if out.contains(&x) {
                return Err(self.err(
                    a.pos,
                    format!("found the {what} `{}` twice, expected each once", a.text),
                ));
            }
            out.push(x);
        }
        Ok(out)
    }

    /// The derivative of the coordinate `x` along `indep`.
    fn next_derivative(&mut self, x: Id, indep: &str, at: Pos) -> Result<Id, ModelError> {
        let v = self.ctx.name(indep);
        self.ctx
            .total_derivative(x, v)
            .map_err(|e| self.engine_err(at, e))
    }

    /// An ode `x′ = f(x)` is closed: the derivative of every state variable
    /// is a state variable or an unknown, and every unknown is the
    /// derivative of a state variable, or its equation would be dropped.
    fn check_ode_state(
        &mut self,
        items: &[String],
        unknowns: &[Id],
        unknown_spans: &[Spanned],
        state: &[Id],
        state_spans: &[Spanned],
        indep: &str,
    ) -> Result<(), ModelError> {
        let mut derivatives = Vec::with_capacity(state.len());
        for (&x, sp) in state.iter().zip(state_spans) {
            let dx = self.next_derivative(x, indep, sp.pos)?;
            if !state.contains(&dx) && !unknowns.contains(&dx) {
                return Err(self.err(
                    sp.pos,
                    format!(
                        "the derivative {} of the state variable `{}` is neither in the state nor an unknown, expected a closed system x′ = f(x)",
                        tethys_derive::text(&self.ctx, dx),
                        sp.text
                    ),
                ));
            }
            derivatives.push(dx);
        }
        for ((&u, sp), item) in unknowns.iter().zip(unknown_spans).zip(items) {
            if !derivatives.contains(&u) {
                let lower = self.lower_derivatives(u);
                return Err(self.err(
                    sp.pos,
                    format!(
                        "the unknown `{}` is the derivative of no state variable, so `{item}` would be dropped; expected the state to include {}",
                        sp.text,
                        lower.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The coordinate `x` is a derivative of and the derivatives between, as
    /// printed: `φ, φ̇` for `φ̈`.
    fn lower_derivatives(&mut self, x: Id) -> Vec<String> {
        let Node::Coord { name, order, wrt } = self.ctx.node(x).clone() else {
            return Vec::new();
        };
        (0..order)
            .map(|k| {
                let c = self.ctx.coord_n(name, k, wrt);
                tethys_derive::text(&self.ctx, c)
            })
            .collect()
    }

    /// A mass system's unknowns are accelerations: `ẏ` among them is named
    /// as such, not reported as a state that does not fit.
    fn check_mass_unknowns(
        &mut self,
        unknowns: &[Id],
        spans: &[Spanned],
    ) -> Result<(), ModelError> {
        for (&u, sp) in unknowns.iter().zip(spans) {
            if matches!(self.ctx.node(u), Node::Coord { order: 2, .. }) {
                continue;
            }
            // `distinct_symbols` let only coordinates and their derivatives
            // through, so the acceleration to name is that coordinate's.
            let want = match self.ctx.node(u).clone() {
                Node::Coord { name, wrt, .. } => {
                    let q = self.ctx.coord_n(name, 0, wrt);
                    let a = self.ctx.coord_n(name, 2, wrt);
                    format!(
                        "`{}`, the acceleration of {}",
                        tethys_derive::text(&self.ctx, a),
                        tethys_derive::text(&self.ctx, q)
                    )
                }
                _ => "q̈".to_owned(),
            };
            return Err(self.err(
                sp.pos,
                format!(
                    "found the unknown `{}`, which is no acceleration, expected a second derivative, here {want}, since `emit mass` solves M q̈ = f for the accelerations",
                    sp.text
                ),
            ));
        }
        Ok(())
    }

    /// A mass system's state is the pairs (q, q̇) of its unknowns q̈, in
    /// their order, which is how the emitted code reads it.
    fn check_mass_state(
        &mut self,
        unknowns: &[Id],
        state: &[Id],
        state_s: &Spanned,
        indep: &str,
    ) -> Result<(), ModelError> {
        let mut ok = state.len() == 2 * unknowns.len();
        for (i, &u) in unknowns.iter().enumerate() {
            if !ok {
                break;
            }
            let q = self.next_derivative(state[2 * i], indep, state_s.pos)?;
            let v = self.next_derivative(state[2 * i + 1], indep, state_s.pos)?;
            ok = q == state[2 * i + 1] && v == u;
        }
        if ok {
            return Ok(());
        }
        let names: Vec<String> = unknowns
            .iter()
            .map(|&u| tethys_derive::text(&self.ctx, u))
            .collect();
        Err(self.err(
            state_s.pos,
            format!(
                "found the state `{}`, expected each coordinate of the unknowns {} followed by its velocity, in the unknowns' order",
                state_s.text,
                names.join(", ")
            ),
        ))
    }

    /// Whether `e` depends on `x`: its partial derivative is not an exact zero.
    fn depends_on(&mut self, e: Id, x: Id, at: Pos) -> Result<bool, ModelError> {
        let d = self
            .ctx
            .diff(e, x)
            .map_err(|err| self.engine_err(at, err))?;
        let zero = self
            .ctx
            .is_identically_zero(d)
            .map_err(|err| self.engine_err(at, err))?;
        Ok(!zero)
    }

    /// Checks that `M q̈ = F` is a well-posed mass-matrix system before any
    /// code is emitted: each equation is linear in the accelerations, the
    /// mass matrix does not depend on the velocities (which is what a kinetic
    /// energy quadratic in the velocities gives), and it is not singular.
    /// A model that fails any of these would emit code that silently yields
    /// NaN or a wrong acceleration, so it is rejected here with its line.
    fn check_mass_system(
        &mut self,
        items: &[String],
        exprs: &[Id],
        unknowns: &[Id],
        state: &[Id],
        at: Pos,
    ) -> Result<(), ModelError> {
        let matrix = self.mass_matrix(items, exprs, unknowns, state, at)?;
        self.check_no_zero_column(&matrix, unknowns, at)?;
        self.check_regular_somewhere(&matrix, unknowns.len(), items, at)
    }

    /// The entries ∂E_i/∂q̈_j, row by row, each checked to be free of the
    /// accelerations (the equations are linear in them) and of the
    /// velocities (M depends on the coordinates alone).
    fn mass_matrix(
        &mut self,
        items: &[String],
        exprs: &[Id],
        unknowns: &[Id],
        state: &[Id],
        at: Pos,
    ) -> Result<Vec<Id>, ModelError> {
        let velocities: Vec<Id> = state
            .iter()
            .copied()
            .filter(|&x| matches!(self.ctx.node(x), Node::Coord { order, .. } if *order >= 1))
            .collect();
        let mut matrix = Vec::with_capacity(exprs.len() * unknowns.len());
        for (item, &e) in items.iter().zip(exprs) {
            let e = engine!(self, at, self.ctx.expand_definitions(e));
            for &u in unknowns {
                let m = engine!(self, at, self.ctx.diff(e, u));
                if self.depends_on(m, u, at)? {
                    return Err(self.err(
                        at,
                        format!(
                            "`{item}` is not linear in {}, expected equations linear in the accelerations for a mass-matrix system",
                            tethys_derive::text(&self.ctx, u)
                        ),
                    ));
                }
                for &v in &velocities {
                    if self.depends_on(m, v, at)? {
                        return Err(self.err(
                            at,
                            format!(
                                "the mass-matrix entry ∂{item}/∂{} depends on {}, expected a kinetic energy quadratic in the velocities, so that M depends on the coordinates alone",
                                tethys_derive::text(&self.ctx, u),
                                tethys_derive::text(&self.ctx, v)
                            ),
                        ));
                    }
                }
                matrix.push(m);
            }
        }
        Ok(matrix)
    }

    /// A column of zeros: an acceleration that no equation contains, the
    /// plainest way for M to be singular, named in the error.
    fn check_no_zero_column(
        &mut self,
        matrix: &[Id],
        unknowns: &[Id],
        at: Pos,
    ) -> Result<(), ModelError> {
        let n = unknowns.len();
        for (j, &u) in unknowns.iter().enumerate() {
            let mut zero_column = true;
            for i in 0..n {
                if !engine!(self, at, self.ctx.is_identically_zero(matrix[i * n + j])) {
                    zero_column = false;
                    break;
                }
            }
            if zero_column {
                return Err(self.err(
                    at,
                    format!(
                        "the mass matrix is singular: no equation contains {}, expected a kinetic energy that involves every velocity",
                        tethys_derive::text(&self.ctx, u)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A singular matrix without a zero column shows as a vanishing pivot
    /// at every one of a few reproducible random points; one regular point
    /// suffices to show that M is generically invertible.
    fn check_regular_somewhere(
        &mut self,
        matrix: &[Id],
        n: usize,
        items: &[String],
        at: Pos,
    ) -> Result<(), ModelError> {
        let mut atoms = Vec::new();
        for &m in matrix {
            for a in self.ctx.free_atoms(m) {
                if !atoms.contains(&a) {
                    atoms.push(a);
                }
            }
        }
        let mut rng = tethys_derive::eval::SplitMix(0x7e7_4a55);
        for _ in 0..MASS_PROBES {
            let point: tethys_derive::Point = atoms
                .iter()
                .map(|&x| (x, 0.3 + 1.4 * rng.next_f64()))
                .collect();
            let mut values = Vec::with_capacity(matrix.len());
            for &m in matrix {
                values.push(engine!(self, at, self.ctx.eval(m, &point)));
            }
            if values.iter().all(|v| v.is_finite()) && !numerically_singular(&mut values, n) {
                return Ok(());
            }
        }
        Err(self.err(
            at,
            format!(
                "the mass matrix of {} is singular at {MASS_PROBES} random points, expected a kinetic energy positive definite in the velocities",
                items.join(", ")
            ),
        ))
    }
}

/// How many random points the singularity check of a mass matrix tries.
const MASS_PROBES: usize = 5;

/// Gaussian elimination with partial pivoting on the row-major `n × n`
/// matrix `a`: whether a pivot vanishes relative to the largest entry.
fn numerically_singular(a: &mut [f64], n: usize) -> bool {
    let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return true;
    }
    for k in 0..n {
        let (p, pivot) = (k..n)
            .map(|i| (i, a[i * n + k].abs()))
            .fold((k, -1.0), |best, x| if x.1 > best.1 { x } else { best });
        if pivot <= 1e-10 * scale {
            return true;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        for i in k + 1..n {
            let f = a[i * n + k] / a[k * n + k];
            for j in k..n {
                a[i * n + j] -= f * a[k * n + j];
            }
        }
    }
    false
}
