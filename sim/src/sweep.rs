//! Sweeps: a grid of cases over parameters or initial values, run on all
//! cores, one summary row per case; `--shard K/N` runs the K-th of N
//! contiguous slices, so that N machines (a Slurm job array, a Kubernetes
//! indexed job) each run one and their summaries concatenate in grid order.

use crate::case_file::{Setting, Value};
use crate::runner::{self, Case};
use anyhow::{Result, anyhow, bail};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// One swept name and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The parameter or state variable, as the case names it.
    pub name: String,
    /// Its values, in order.
    pub values: Vec<f64>,
}

/// Parses a range `a:b:n` (n evenly spaced values from a to b inclusive), a
/// list `v1,v2,…` or a single number.
pub fn axis(name: &str, s: &Setting) -> Result<Axis> {
    let text = match &s.value {
        Value::Number(v) => {
            return Ok(Axis {
                name: name.into(),
                values: vec![*v],
            });
        }
        Value::Text(t) => t.clone(),
    };
    let num = |part: &str| -> Result<f64> {
        let set = Setting {
            value: Value::Text(part.trim().to_owned()),
            ..s.clone()
        };
        runner::constant(name, &set)
    };
    let values = if text.contains(':') {
        let parts: Vec<&str> = text.split(':').collect();
        let [a, b, n] = parts.as_slice() else {
            bail!(
                "{}: sweep {name} = {text:?}, expected START:END:COUNT",
                s.loc
            );
        };
        let (a, b) = (num(a)?, num(b)?);
        let n: usize = n.trim().parse().map_err(|_| {
            anyhow!(
                "{}: sweep {name} = {text:?}: the count {n:?} is not a whole number",
                s.loc
            )
        })?;
        if n == 0 || n > 1_000_000 {
            bail!(
                "{}: sweep {name} = {text:?}: the count {n}, expected 1 to 1,000,000",
                s.loc
            );
        }
        if n == 1 {
            vec![a]
        } else {
            (0..n)
                .map(|i| {
                    if i + 1 == n {
                        b
                    } else {
                        a + (b - a) * i as f64 / (n - 1) as f64
                    }
                })
                .collect()
        }
    } else {
        text.split(',').map(num).collect::<Result<Vec<_>>>()?
    };
    Ok(Axis {
        name: name.into(),
        values,
    })
}

/// The grid's points: every combination, the last axis varying fastest.
pub fn grid(axes: &[Axis]) -> Vec<Vec<f64>> {
    let mut points = vec![Vec::new()];
    for a in axes {
        let mut next = Vec::with_capacity(points.len() * a.values.len());
        for p in &points {
            for &v in &a.values {
                let mut q = p.clone();
                q.push(v);
                next.push(q);
            }
        }
        points = next;
    }
    points
}

/// Parses `K/N` with 1 ≤ K ≤ N.
pub fn shard(s: &str) -> Result<(usize, usize)> {
    let bad = || anyhow!("--shard {s:?}: expected K/N with 1 ≤ K ≤ N, e.g. 3/8");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The indices of shard `k` of `n` over `len` points: a contiguous slice,
/// the slices of 1..=n covering 0..len once, in order.
pub fn shard_range(len: usize, (k, n): (usize, usize)) -> std::ops::Range<usize> {
    (len * (k - 1) / n)..(len * k / n)
}

/// A finished sweep: the summary CSV and what it cost.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The summary, one row per case (a header only in the first shard).
    pub csv: String,
    /// The cases run.
    pub cases: usize,
    /// Those that failed (their rows say why).
    pub failed: usize,
    /// The wall time of the whole sweep.
    pub wall: Duration,
    /// The threads it ran on.
    pub threads: usize,
}

/// Runs the grid's slice in parallel and writes one row per case.
pub fn run(base: &Case, axes: &[Axis], shard: Option<(usize, usize)>) -> Result<Sweep> {
    let e = base.entry;
    // Where each axis writes: a parameter slot or a state slot.
    let mut targets = Vec::new();
    for a in axes {
        let t = if let Some(i) = runner::position(e.params, &a.name) {
            (true, i)
        } else if let Some(i) = runner::position(e.state, &a.name) {
            (false, i)
        } else {
            bail!(
                "cannot sweep `{}`: not a parameter or state variable of {}",
                a.name,
                e.id()
            );
        };
        // Two spellings of one name in a case file (`θ` and `theta`) would
        // make a grid of the variable against itself.
        if let Some(k) = targets.iter().position(|&u| u == t) {
            bail!(
                "cannot sweep `{}` and `{}`: they name one variable of {}; sweep it once",
                axes[k].name,
                a.name,
                e.id()
            );
        }
        targets.push(t);
    }
    let points = grid(axes);
    let range = match shard {
        Some(s) => shard_range(points.len(), s),
        None => 0..points.len(),
    };
    let start = Instant::now();
    // Interpreted inputs fold the parameters in, so a grid over parameters
    // compiles them for each case; one over initial states only once for
    // each group of cases that rayon hands a worker (`map_init`), not once
    // per case. Compiled inputs read the parameters at run time and serve
    // every case of either grid.
    let shared = runner::compiled(base).is_some() || !targets.iter().any(|&(param, _)| param);
    let rows: Vec<String> = range
        .clone()
        .into_par_iter()
        .map_init(
            || shared.then(|| runner::prepare(base)),
            |inputs, i| row(base, inputs.as_ref(), &targets, i, &points[i]),
        )
        .collect();
    let wall = start.elapsed();
    let failed = rows.iter().filter(|r| r.contains(",failed,")).count();
    let mut csv = String::new();
    if shard.is_none_or(|(k, _)| k == 1) {
        csv.push_str(&header(base, axes));
    }
    for r in &rows {
        csv.push_str(r);
    }
    Ok(Sweep {
        csv,
        cases: rows.len(),
        failed,
        wall,
        threads: rayon::current_num_threads(),
    })
}

fn header(base: &Case, axes: &[Axis]) -> String {
    let e = base.entry;
    let mut h = vec!["case".to_owned()];
    h.extend(axes.iter().map(|a| a.name.clone()));
    h.extend(["status", "rhs_evals", "accepted", "rejected", "wall_s"].map(String::from));
    let cols = runner::columns(e);
    h.extend(cols[1..=e.state.len()].iter().map(|c| format!("final {c}")));
    h.extend(e.monitors.iter().map(|m| format!("drift {}", m.name)));
    h.push("error".into());
    let quoted: Vec<String> = h.iter().map(|c| quote(c)).collect();
    format!("{}\n", quoted.join(","))
}

fn quote(c: &str) -> String {
    if c.contains([',', '"', '\n']) {
        format!("\"{}\"", c.replace('"', "\"\""))
    } else {
        c.to_owned()
    }
}

/// One case of the grid as a summary row; a failure is a row that says why.
/// `inputs` holds the inputs prepared for `base` where they serve every
/// case: compiled ones, or where the grid leaves the parameters alone.
fn row(
    base: &Case,
    inputs: Option<&Result<runner::Inputs>>,
    targets: &[(bool, usize)],
    i: usize,
    point: &[f64],
) -> String {
    let mut case = base.clone();
    for (&(param, slot), &v) in targets.iter().zip(point) {
        if param {
            case.params[slot] = v;
        } else {
            case.x0[slot] = v;
        }
    }
    // Only the end state and the monitors' drift go into the summary.
    case.samples = case.samples.min(runner::DEFAULT_SAMPLES);
    let mut cells: Vec<String> = vec![i.to_string()];
    cells.extend(point.iter().map(|v| format!("{v:?}")));
    let e = base.entry;
    let blanks = 4 + e.state.len() + e.monitors.len();
    let outcome = match inputs {
        Some(Ok(inputs)) => runner::integrate(&case, inputs),
        Some(Err(err)) => Err(anyhow!("{err:#}")),
        None => runner::run(&case),
    };
    match outcome {
        Ok(o) => {
            let st = o.run.stats;
            cells.push("ok".into());
            cells.extend([st.rhs_evals, st.accepted, st.rejected].map(|v| v.to_string()));
            cells.push(format!("{:?}", o.wall.as_secs_f64()));
            let last = o.run.rows().last().map(<[f64]>::to_vec).unwrap_or_default();
            cells.extend(last[1..=e.state.len()].iter().map(|v| format!("{v:?}")));
            for k in 0..e.monitors.len() {
                cells.push(format!("{:?}", runner::drift(&case, &o, k).3));
            }
            cells.push(String::new());
        }
        Err(err) => {
            cells.push("failed".into());
            cells.extend(std::iter::repeat_n(String::new(), blanks));
            cells.push(quote(&format!("{err:#}")));
        }
    }
    format!("{}\n", cells.join(","))
}

/// The sweep axes of a case file and of `--sweep` flags, the flags last.
pub fn axes(
    from_file: &BTreeMap<String, Setting>,
    flags: &[(String, Setting)],
) -> Result<Vec<Axis>> {
    let mut out: Vec<Axis> = Vec::new();
    for (name, s) in from_file
        .iter()
        .map(|(n, s)| (n.clone(), s.clone()))
        .chain(flags.iter().cloned())
    {
        let a = axis(&name, &s)?;
        match out
            .iter_mut()
            .find(|x| runner::canon(&x.name) == runner::canon(&name))
        {
            Some(x) => *x = a,
            None => out.push(a),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    //! Ranges, grids and shards.

    use super::*;
    use crate::case_file::Loc;

    fn set(t: &str) -> Setting {
        Setting {
            value: Value::Text(t.into()),
            loc: Loc("--sweep".into()),
            start: None,
        }
    }

    #[test]
    fn ranges_lists_and_errors() {
        assert_eq!(axis("e", &set("0:0.5:3")).unwrap().values, [0.0, 0.25, 0.5]);
        assert_eq!(axis("e", &set("1, 2,4")).unwrap().values, [1.0, 2.0, 4.0]);
        assert_eq!(
            axis("e", &set("0:2 π:2")).unwrap().values[1],
            2.0 * std::f64::consts::PI
        );
        assert!(axis("e", &set("0:1")).is_err());
        assert!(axis("e", &set("0:1:0")).is_err());
        assert!(axis("e", &set("0:1:x")).is_err());
        assert!(axis("e", &set("a,b")).is_err());
    }

    #[test]
    fn shards_cover_the_grid_once_in_order() {
        for len in [0, 1, 5, 17, 100] {
            for n in 1..=7 {
                let mut all = Vec::new();
                for k in 1..=n {
                    all.extend(shard_range(len, (k, n)));
                }
                assert_eq!(all, (0..len).collect::<Vec<_>>(), "len {len}, n {n}");
            }
        }
        assert_eq!(shard("3/8").unwrap(), (3, 8));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(shard(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_grid_varies_the_last_axis_fastest() {
        let g = grid(&[
            Axis {
                name: "a".into(),
                values: vec![1.0, 2.0],
            },
            Axis {
                name: "b".into(),
                values: vec![10.0, 20.0, 30.0],
            },
        ]);
        assert_eq!(g.len(), 6);
        assert_eq!(g[1], [1.0, 20.0]);
        assert_eq!(g[3], [2.0, 10.0]);
    }

    /// The final state of each row, as the summary prints it.
    fn finals(csv: &str, n: usize) -> Vec<String> {
        csv.lines()
            .skip(1)
            .map(|l| {
                let cells: Vec<&str> = l.split(',').collect();
                assert_eq!(cells[2], "ok", "{l}");
                cells[7..7 + n].join(",")
            })
            .collect()
    }

    /// A grid over initial states shares one compilation of the inputs, and
    /// one over a parameter that an input reads compiles them per case: both
    /// give each case's own run to the bit.
    #[test]
    fn sweeps_give_each_case_its_own_run() {
        let src = r#"model = "tss"
system = "libration"
span = [0, "2 π"]
[parameters]
e = 0.05
[initial]
"θ" = 0
"θ′" = 0
"φ" = 0.1
"φ′" = 0
[inputs]
"G̃" = "0.02 + e cos(ν)"
"Q̃_θ" = "0"
"Q̃_φ" = "e/10"
"#;
        let s = crate::case_file::parse(src, "t.toml").unwrap();
        let base = runner::resolve(&s).unwrap();
        for (name, values, param) in [("φ", [0.05, 0.2], false), ("e", [0.0, 0.1], true)] {
            let axes = [Axis {
                name: name.into(),
                values: values.to_vec(),
            }];
            let sweep = run(&base, &axes, None).unwrap();
            let got = finals(&sweep.csv, 4);
            for (k, v) in values.iter().enumerate() {
                let mut case = base.clone();
                if param {
                    case.params[0] = *v;
                } else {
                    case.x0[2] = *v;
                }
                case.samples = case.samples.min(runner::DEFAULT_SAMPLES);
                let o = runner::run(&case).unwrap();
                let last = o.run.rows().last().unwrap().to_vec();
                let want: Vec<String> = last[1..=4].iter().map(|x| format!("{x:?}")).collect();
                assert_eq!(got[k], want.join(","), "{name} = {v}");
            }
        }
    }
}
