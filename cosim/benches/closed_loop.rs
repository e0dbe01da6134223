//! Closed-loop throughput of the master, one command for every ratio:
//!
//! ```text
//! cargo bench -p cosim --bench closed_loop                   # full, ~10 s after the build
//! FTT_BENCH_QUICK=1 cargo bench -p cosim --bench closed_loop # ~2 s (CI smoke test)
//! ```
//!
//! Run without `--bench` (as `cargo test --benches` does) it is quick too.
//! Other knobs: `FTT_BENCH_FMU_DIR=<dir>` takes the FMUs from a folder
//! instead of packaging them; `FTT_BENCH_ONLY=a|b|c|raw-b|raw-c|b3|c3|load|sweep|iso|
//! threads-<variant>` runs one part alone (for `perf record`);
//! `FTT_BENCH_VERBOSE=1` says how many sweep runs built a new system.
//!
//! The same work for every variant: the gantry case `gantry_thm5_M200`
//! (GantryController, feedthrough mode, + GantryDiscretePlant), Gauss-Seidel,
//! per communication point plant.y1 -> controller.y1, plant.y2 ->
//! controller.y2, controller.u1 -> plant.u1, then doStep on both; nothing
//! recorded unless said.
//!
//! * (a) native controller + native plant, through [`System`];
//! * (b) controller FMU + native plant, through [`System`];
//! * (c) controller FMU + plant FMU, through [`System`];
//! * raw (b) / raw (c): the same fmi2GetReal/SetReal/DoStep calls through the
//!   raw function pointers ([`cosim::import::binding::RawCalls`]), no checks,
//!   the native plant called directly;
//! * (b3) / (c3): (b) and (c) with the same models as FMI 3.0 FMUs (the
//!   `fmi3/` folder of the package), through the same [`System`]: the
//!   FMI 3.0 loop's cost against the FMI 2.0 one's (target <= 1.1x);
//! * (d) fmpy's `FMU2Slave` on the same two FMUs
//!   (`tests/python/bench_fmpy_loop.py`, a subprocess), skipped if no Python
//!   with fmpy is found (`$FTT_PYTHON`, `./.venv/bin/python`,
//!   `/tmp/venv/bin/python`).
//!
//! A separate section (`benches/isolated/`) times (b) with the controller
//! FMU in a process of its own (`cosim::isolate`) against (b) in-process,
//! interleaved; `FTT_BENCH_ONLY=iso` runs it alone.
//!
//! Then FMU load time, memory per instance, allocations per step (the
//! master's, by a counting global allocator; the whole process's, FMU
//! included, by valgrind if present), and a 64-run sweep on 1 and 2 threads.
//! The FMUs are packaged at start from `libfmu.so` (found by
//! `fmu::package::find_cdylib`, or `$FTT_FMU_LIB`).
//!
//! Exit status 1 if a hard check fails: a master-side allocation per step
//! when not recording, a variant whose final state differs from the
//! others', or a failed sweep run. Speed targets are reported, not enforced.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::Ordering;
use std::time::Instant;

use cosim::algorithm::{Scheme, System};
use cosim::fmu_component::FmuComponent;
use cosim::import::Fmu;
use cosim::native::NativeBlock;
use cosim::paper::{paper_cases, Case, DesignValue};
use cosim::record::{MemoryRecorder, Observer};
use cosim::simulator::Simulator;
use cosim::sweep::{sweep_with, Axis, SweepOptions};
use cosim::system::{ComponentSpec, FmuCache, ParamValue, Source, SystemSpec};

mod ffi;
mod isolated;
use ffi::{allocs, heap_in_use, rss_bytes, Raw, ALLOC_BYTES};

/// CPU time of the whole machine and of this process (with its waited-for
/// children), in clock ticks, from `/proc/stat` and `/proc/self/stat`.
#[derive(Clone, Copy)]
struct CpuTicks {
    machine_busy: u64,
    machine_total: u64,
    own: u64,
}

fn cpu_ticks() -> Option<CpuTicks> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let cpu: Vec<u64> = stat.lines().next()?.split_whitespace().skip(1).filter_map(|v| v.parse().ok()).collect();
    // user nice system idle iowait irq softirq steal ...
    let total: u64 = cpu.iter().take(8).sum();
    let idle = cpu.get(3)? + cpu.get(4)?;
    let own = std::fs::read_to_string("/proc/self/stat").ok()?;
    // After the parenthesised command name come fields 3, 4, ...; utime,
    // stime, cutime, cstime are fields 14 to 17.
    let fields: Vec<&str> = own.rsplit_once(')')?.1.split_whitespace().collect();
    let field = |n: usize| fields.get(n - 3).and_then(|v| v.parse::<u64>().ok());
    let own = field(14)? + field(15)? + field(16)? + field(17)?;
    Some(CpuTicks { machine_busy: total - idle, machine_total: total, own })
}

/// The share of the machine's CPU that other processes used between two
/// snapshots (0 = this bench had the machine to itself).
fn others_share(a: Option<CpuTicks>, b: Option<CpuTicks>) -> Option<f64> {
    let (a, b) = (a?, b?);
    let total = b.machine_total.checked_sub(a.machine_total)?;
    if total == 0 {
        return None;
    }
    let others = (b.machine_busy - a.machine_busy).saturating_sub(b.own - a.own);
    Some(others as f64 / total as f64)
}

// ------------------------------------------------------------- the system

const CASE: &str = "gantry_thm5_M200";

/// Where the components come from.
#[derive(Clone, Copy)]
enum Src<'a> {
    Native,
    Fmu(&'a Fmu),
    /// The FMU in a process of its own (`cosim::isolate`).
    Isolated(&'a cosim::isolate::IsolatedFmu),
}

struct Fmus {
    dir: PathBuf,
    plant: Fmu,
    controller: Fmu,
    /// The same two models as FMI 3.0 FMUs (`dir/fmi3/`).
    plant3: Fmu,
    controller3: Fmu,
}

fn the_case() -> Case {
    paper_cases().into_iter().find(|c| c.name == CASE).expect("the gantry case gantry_thm5_M200 is in paper_cases()")
}

fn set_real(c: &mut dyn Simulator, name: &str, v: f64) {
    let vr = c.port(name).unwrap_or_else(|| panic!("{} has no variable {name}", c.name())).1.vr;
    c.set_real(vr, v).unwrap_or_else(|e| panic!("set {name}: {e}"));
}
fn set_integer(c: &mut dyn Simulator, name: &str, v: i32) {
    let at = c.port(name).unwrap_or_else(|| panic!("{} has no variable {name}", c.name())).1.access();
    c.set_value(at, &cosim::value::Value::Int32(v)).unwrap_or_else(|e| panic!("set {name}: {e}"));
}
fn vr(c: &dyn Simulator, name: &str) -> u32 {
    c.port(name).unwrap_or_else(|| panic!("{} has no variable {name}", c.name())).1.vr
}

/// The parameters of `cosim::paper::build` (feedthrough mode), without probes.
fn configure(case: &Case, plant: &mut dyn Simulator, controller: &mut dyn Simulator) {
    set_real(plant, "y1_start", case.y0[0]);
    set_real(plant, "y2_start", case.y0[1]);
    set_real(controller, "y1", case.y0[0]);
    set_real(controller, "y2", case.y0[1]);
    set_integer(controller, "law", case.law_index);
    set_integer(controller, "mode", 0);
    match case.design {
        DesignValue::M(m) => set_integer(controller, "M", i32::try_from(m).expect("M fits i32")),
        _ => panic!("{CASE} has an M design"),
    }
}

fn component(from: Src, name: &str, kind: plants::model::ModelKind) -> Box<dyn Simulator> {
    match from {
        Src::Native => Box::new(NativeBlock::new(name, kind)),
        Src::Fmu(f) => Box::new(FmuComponent::new(f, name).unwrap_or_else(|e| panic!("instantiate {name}: {e}"))),
        Src::Isolated(f) => cosim::isolate::spawn(f, name, &isolated::launcher(), None)
            .unwrap_or_else(|e| panic!("start the FMU process of {name}: {e}")),
    }
}

/// The gantry loop through the master, initialized, no probes.
fn system(case: &Case, plant: Src, controller: Src, steps: u64) -> System {
    let mut p = component(plant, "plant", case.plant.plant_kind());
    let mut c =
        component(controller, "controller", case.plant.controller_kind().expect("the paper's plants are registered"));
    configure(case, p.as_mut(), c.as_mut());
    let period = (case.plant.plant_kind().info)().step_size;
    let mut s = System::new(period, Scheme::GaussSeidel);
    s.add(p);
    s.add(c);
    for (from, to) in [("plant.y1", "controller.y1"), ("plant.y2", "controller.y2"), ("controller.u1", "plant.u1")] {
        s.connect(from, to).unwrap_or_else(|e| panic!("connect {from} -> {to}: {e}"));
    }
    s.initialize(period * steps as f64).unwrap_or_else(|e| panic!("initialize: {e}"));
    s
}

/// Plant y1, y2 of a finished run.
fn final_state(s: &mut System) -> (f64, f64) {
    let p = s.component_mut(0);
    let (a, b) = (vr(p, "y1"), vr(p, "y2"));
    (p.get_real(a).expect("plant y1"), p.get_real(b).expect("plant y2"))
}

/// Initializes a plant and controller pair as `System::initialize` does:
/// plant first, its outputs into the controller's inputs, then the controller.
fn initialize_pair(case: &Case, plant: &mut dyn Simulator, controller: &mut dyn Simulator, steps: u64) {
    let stop = (case.plant.plant_kind().info)().step_size * steps as f64;
    plant.enter_initialization(0.0, stop).expect("plant enter initialization");
    controller.enter_initialization(0.0, stop).expect("controller enter initialization");
    plant.exit_initialization().expect("plant exit initialization");
    for y in ["y1", "y2"] {
        let v = plant.get_real(vr(plant, y)).expect("plant y");
        controller.set_real(vr(controller, y), v).expect("controller y");
    }
    controller.exit_initialization().expect("controller exit initialization");
}

// ------------------------------------------------------------ the variants

/// One timed run; returns (seconds, final plant y1, y2, master allocations).
type Sample = (f64, (f64, f64), u64);

fn run_system(case: &Case, plant: Src, controller: Src, steps: u64) -> Sample {
    let mut s = system(case, plant, controller, steps);
    let before = allocs();
    let start = Instant::now();
    s.run(steps, &mut []).unwrap_or_else(|e| panic!("run: {e}"));
    let secs = start.elapsed().as_secs_f64();
    let n = allocs() - before;
    (secs, final_state(&mut s), n)
}

/// (b) with a memory recorder of every step (for the record, not a target).
fn run_recording(case: &Case, controller: &Fmu, steps: u64) -> Sample {
    let mut s = system(case, Src::Native, Src::Fmu(controller), steps);
    for (col, path) in [
        ("y1", "plant.y1"),
        ("y2", "plant.y2"),
        ("u1", "controller.u1"),
        ("r1", "controller.r1"),
        ("err", "controller.err"),
    ] {
        s.probe(col, path).unwrap_or_else(|e| panic!("probe {path}: {e}"));
    }
    let mut memory = MemoryRecorder::with_capacity(steps as usize + 1);
    let before = allocs();
    let start = Instant::now();
    {
        let mut observers: [&mut dyn Observer; 1] = [&mut memory];
        s.run(steps, &mut observers).unwrap_or_else(|e| panic!("run: {e}"));
    }
    let secs = start.elapsed().as_secs_f64();
    let n = allocs() - before;
    (secs, final_state(&mut s), n)
}

/// The bare loop: the same FMI calls through the raw function pointers, no
/// status checks in the loop (they are OR-ed and looked at once after it),
/// the native plant (if not an FMU) called directly.
fn run_raw(case: &Case, plant_fmu: Option<&Fmu>, controller_fmu: &Fmu, steps: u64) -> Sample {
    let h = (case.plant.plant_kind().info)().step_size;
    let mut controller = FmuComponent::new(controller_fmu, "controller").expect("instantiate controller");
    let (cy1, cy2, cu1) = (vr(&controller, "y1"), vr(&controller, "y2"), vr(&controller, "u1"));
    match plant_fmu {
        None => {
            let mut plant = NativeBlock::new("plant", case.plant.plant_kind());
            configure(case, &mut plant, &mut controller);
            initialize_pair(case, &mut plant, &mut controller, steps);
            let (py1, py2, pu1) = (vr(&plant, "y1"), vr(&plant, "y2"), vr(&plant, "u1"));
            let c = Raw::new(controller.instance_mut().raw_calls().expect("an FMI 2.0 controller"));
            let before = allocs();
            let start = Instant::now();
            let mut status = 0;
            for k in 0..=steps {
                let y1 = plant.get_real(py1).expect("plant y1");
                let y2 = plant.get_real(py2).expect("plant y2");
                let mut u = 0.0;
                status |= c.set(cy1, y1);
                status |= c.set(cy2, y2);
                status |= c.get(cu1, &mut u);
                plant.set_real(pu1, u).expect("plant u1");
                if k == steps {
                    break;
                }
                let t = k as f64 * h;
                plant.do_step(t, h).expect("plant step");
                status |= c.do_step(t, h);
            }
            let secs = start.elapsed().as_secs_f64();
            let n = allocs() - before;
            assert_eq!(status, 0, "an FMI call of the raw loop did not return fmi2OK");
            let y = (plant.get_real(py1).expect("y1"), plant.get_real(py2).expect("y2"));
            (secs, y, n)
        }
        Some(pf) => {
            let mut plant = FmuComponent::new(pf, "plant").expect("instantiate plant");
            configure(case, &mut plant, &mut controller);
            initialize_pair(case, &mut plant, &mut controller, steps);
            let (py1, py2, pu1) = (vr(&plant, "y1"), vr(&plant, "y2"), vr(&plant, "u1"));
            let p = Raw::new(plant.instance_mut().raw_calls().expect("an FMI 2.0 plant"));
            let c = Raw::new(controller.instance_mut().raw_calls().expect("an FMI 2.0 controller"));
            let before = allocs();
            let start = Instant::now();
            let mut status = 0;
            let (mut y1, mut y2, mut u) = (0.0, 0.0, 0.0);
            for k in 0..=steps {
                status |= p.get(py1, &mut y1);
                status |= c.set(cy1, y1);
                status |= p.get(py2, &mut y2);
                status |= c.set(cy2, y2);
                status |= c.get(cu1, &mut u);
                status |= p.set(pu1, u);
                if k == steps {
                    break;
                }
                let t = k as f64 * h;
                status |= p.do_step(t, h);
                status |= c.do_step(t, h);
            }
            let secs = start.elapsed().as_secs_f64();
            let n = allocs() - before;
            assert_eq!(status, 0, "an FMI call of the raw loop did not return fmi2OK");
            p.get(py1, &mut y1);
            p.get(py2, &mut y2);
            (secs, (y1, y2), n)
        }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

// ----------------------------------------------------------------- fmpy (d)

fn workspace_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().unwrap_or(manifest).to_path_buf()
}

/// A Python that imports fmpy: `$FTT_PYTHON`, `./.venv/bin/python`, `/tmp/venv/bin/python`.
fn python() -> Result<PathBuf, String> {
    let mut tried = Vec::new();
    let mut candidates = Vec::new();
    if let Some(p) = std::env::var_os("FTT_PYTHON") {
        candidates.push(PathBuf::from(p));
    }
    candidates.push(workspace_root().join(".venv/bin/python"));
    candidates.push(PathBuf::from("/tmp/venv/bin/python"));
    for c in candidates {
        let ok =
            Command::new(&c).args(["-c", "import fmpy.fmi2"]).output().map(|o| o.status.success()).unwrap_or(false);
        if ok {
            return Ok(c);
        }
        tried.push(c.display().to_string());
    }
    Err(format!("no Python with fmpy (tried {})", tried.join(", ")))
}

/// (d): steps/s and final plant (y1, y2) from the fmpy loop.
fn fmpy_loop(fmu_dir: &Path, case: &Case, steps: u64, repeats: u32) -> Result<(f64, (f64, f64)), String> {
    let py = python()?;
    let script = workspace_root().join("tests/python/bench_fmpy_loop.py");
    let m = match case.design {
        DesignValue::M(m) => m.to_string(),
        _ => "200".into(),
    };
    let out = Command::new(&py)
        .arg(&script)
        .arg(fmu_dir)
        .arg(steps.to_string())
        .args(["--repeats", &repeats.to_string(), "--law", &case.law_index.to_string(), "--M", &m, "--y0"])
        .args([format!("{:e}", case.y0[0]), format!("{:e}", case.y0[1])])
        // numpy's OpenBLAS threads spin next to the loop on a small machine:
        // one thread each, so that fmpy gets its best time.
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("OMP_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .output()
        .map_err(|e| format!("{}: {e}", py.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{} {} failed: {}",
            py.display(),
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let field = |key: &str| -> Result<f64, String> {
        text.lines()
            .find_map(|l| l.strip_prefix(key).and_then(|v| v.trim().parse::<f64>().ok()))
            .ok_or_else(|| format!("no {key:?} in the fmpy script's output: {text}"))
    };
    Ok((field("steps_per_second ")?, (field("final_y1 ")?, field("final_y2 ")?)))
}

// ------------------------------------------------ whole-process allocations

/// Child mode: run (c) `steps` steps and exit (counted by valgrind).
fn alloc_probe_child(dir: &Path, steps: u64) {
    let case = the_case();
    let plant = Fmu::open(&dir.join("GantryDiscretePlant.fmu")).expect("open plant FMU");
    let controller = Fmu::open(&dir.join("GantryController.fmu")).expect("open controller FMU");
    let mut s = system(&case, Src::Fmu(&plant), Src::Fmu(&controller), steps);
    s.run(steps, &mut []).unwrap_or_else(|e| panic!("run: {e}"));
    let y = final_state(&mut s);
    println!("final {} {}", y.0, y.1);
}

/// Allocations per step of the whole process (master and both FMUs, every
/// allocator that ends in malloc), by running (c) under valgrind with two
/// step counts: (allocs(n2) - allocs(n1)) / (n2 - n1).
fn valgrind_allocs_per_step(dir: &Path, n1: u64, n2: u64) -> Result<f64, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let count = |n: u64| -> Result<u64, String> {
        let out = Command::new("valgrind")
            .args(["--tool=memcheck", "--leak-check=no", "--error-exitcode=0"])
            .arg(&exe)
            .env("FTT_BENCH_ALLOC_PROBE", n.to_string())
            .env("FTT_BENCH_FMU_DIR", dir)
            .output()
            .map_err(|e| format!("valgrind: {e}"))?;
        let err = String::from_utf8_lossy(&out.stderr);
        if !out.status.success() {
            return Err(format!("valgrind run failed: {}", err.lines().last().unwrap_or("")));
        }
        // "==123== total heap usage: 1,234 allocs, 1,200 frees, 5,678 bytes allocated"
        let line = err.lines().find(|l| l.contains("total heap usage:")).ok_or("no heap summary from valgrind")?;
        let n = line
            .split("total heap usage:")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .ok_or("bad heap summary")?;
        n.replace(',', "").parse::<u64>().map_err(|e| format!("{n}: {e}"))
    };
    let (a, b) = (count(n1)?, count(n2)?);
    Ok((b as f64 - a as f64) / (n2 - n1) as f64)
}

// ----------------------------------------------------------------- packaging

/// The FMUs: packaged into a temporary folder from `libfmu.so`, or taken
/// from `$FTT_BENCH_FMU_DIR` if set (e.g. `build/fmus`).
fn package() -> (Option<tempfile::TempDir>, Fmus) {
    let open_in = |dir: PathBuf| {
        let open =
            |id: &str| Fmu::open(&dir.join(format!("{id}.fmu"))).unwrap_or_else(|e| panic!("open {id}.fmu: {e}"));
        let open3 = |id: &str| {
            Fmu::open(&dir.join("fmi3").join(format!("{id}.fmu"))).unwrap_or_else(|e| panic!("open fmi3/{id}.fmu: {e}"))
        };
        Fmus {
            plant: open("GantryDiscretePlant"),
            controller: open("GantryController"),
            plant3: open3("GantryDiscretePlant"),
            controller3: open3("GantryController"),
            dir: dir.clone(),
        }
    };
    if let Some(dir) = std::env::var_os("FTT_BENCH_FMU_DIR") {
        eprintln!("FMUs from FTT_BENCH_FMU_DIR={}", Path::new(&dir).display());
        return (None, open_in(PathBuf::from(dir)));
    }
    let lib = fmu::package::find_cdylib()
        .or_else(|e| {
            let fallback = workspace_root().join("target/release/libfmu.so");
            if fallback.is_file() {
                Ok(fallback)
            } else {
                Err(e)
            }
        })
        .unwrap_or_else(|e| {
            panic!("libfmu.so not found ({e}); build it (cargo build --release -p fmu) or set FTT_FMU_LIB")
        });
    let tmp = tempfile::tempdir().expect("a temporary directory for the FMUs");
    fmu::package::package_all(&lib, tmp.path())
        .unwrap_or_else(|e| panic!("packaging the FMUs from {}: {e}", lib.display()));
    eprintln!("FMUs packaged from {} into {}", lib.display(), tmp.path().display());
    let fmus = open_in(tmp.path().to_path_buf());
    (Some(tmp), fmus)
}

/// Best wall time of the same sweep (`sweep_runs` gantry runs, M = 200, 199,
/// ...) on a rayon pool of 1 thread and of 2.
fn sweep_times(fmus: &Fmus, case: &Case, cfg: &Config, failures: &mut Vec<String>) -> [f64; 2] {
    let spec = SystemSpec {
        period: None,
        steps: Some(cfg.steps),
        stop_time: None,
        scheme: Scheme::GaussSeidel,
        components: vec![
            ComponentSpec {
                name: "plant".into(),
                source: Source::Fmu(fmus.dir.join("GantryDiscretePlant.fmu")),
                parameters: vec![
                    ("y1_start".into(), ParamValue::Real(case.y0[0])),
                    ("y2_start".into(), ParamValue::Real(case.y0[1])),
                ],
                isolate: None,
                fmi: Default::default(),
            },
            ComponentSpec {
                name: "controller".into(),
                source: Source::Fmu(fmus.dir.join("GantryController.fmu")),
                parameters: vec![
                    ("y1".into(), ParamValue::Real(case.y0[0])),
                    ("y2".into(), ParamValue::Real(case.y0[1])),
                    ("law".into(), ParamValue::Integer(i64::from(case.law_index))),
                    ("mode".into(), ParamValue::Integer(0)),
                ],
                isolate: None,
                fmi: Default::default(),
            },
        ],
        connections: vec![
            ("plant.y1".into(), "controller.y1".into()),
            ("plant.y2".into(), "controller.y2".into()),
            ("controller.u1".into(), "plant.u1".into()),
        ],
        record: vec![
            ("y1".into(), "plant.y1".into()),
            ("u1".into(), "controller.u1".into()),
            ("err".into(), "controller.err".into()),
        ],
        step_timeout: None,
        output: Default::default(),
        ssp: None,
    };
    let axes = [Axis {
        path: "controller.M".into(),
        values: (0..cfg.sweep_runs as i64).map(|i| ParamValue::Integer(200 - i)).collect(),
    }];
    let mut cache = FmuCache::default();
    for c in &spec.components {
        if let Source::Fmu(p) = &c.source {
            cache.get(&c.name, p).unwrap_or_else(|e| panic!("{e}"));
        }
    }
    let mut sweep_time = [f64::INFINITY; 2];
    for _ in 0..cfg.sweep_repeats {
        for (slot, threads) in [1usize, 2].into_iter().enumerate() {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a rayon pool");
            let start = Instant::now();
            // In-process, as before isolation became the sweep's default.
            let in_process = SweepOptions { build: Default::default() };
            let rows = pool.install(|| sweep_with(&spec, &axes, &cache, &|_| {}, &in_process));
            let t = start.elapsed().as_secs_f64();
            sweep_time[slot] = sweep_time[slot].min(t);
            if std::env::var_os("FTT_BENCH_VERBOSE").is_some() {
                eprintln!(
                    "sweep on {threads} thread(s): {t:.3} s, {} of {} runs built a new system",
                    rows.iter().filter(|r| !r.reused).count(),
                    rows.len()
                );
            }
            let bad: Vec<_> = rows.iter().filter_map(|r| r.error.as_ref()).collect();
            if !bad.is_empty() || rows.len() != cfg.sweep_runs {
                failures.push(format!(
                    "sweep on {threads} thread(s): {} runs, {} failed: {:?}",
                    rows.len(),
                    bad.len(),
                    bad.first()
                ));
            }
        }
    }
    sweep_time
}

// --------------------------------------------------------------------- main

struct Config {
    quick: bool,
    steps: u64,
    rounds: usize,
    load_repeats: usize,
    instances: usize,
    sweep_runs: usize,
    sweep_repeats: usize,
}

fn main() {
    if let (Some(n), Some(dir)) = (std::env::var_os("FTT_BENCH_ALLOC_PROBE"), std::env::var_os("FTT_BENCH_FMU_DIR")) {
        let steps: u64 = n.to_string_lossy().parse().expect("FTT_BENCH_ALLOC_PROBE is a step count");
        alloc_probe_child(Path::new(&dir), steps);
        return;
    }
    // `cargo bench` passes `--bench`; `cargo test --benches` does not: then
    // only the quick smoke run.
    let quick = std::env::var_os("FTT_BENCH_QUICK").is_some_and(|v| !v.is_empty() && v != "0")
        || !std::env::args().any(|a| a == "--bench");
    let cfg = if quick {
        Config { quick, steps: 500, rounds: 5, load_repeats: 3, instances: 8, sweep_runs: 8, sweep_repeats: 1 }
    } else {
        Config { quick, steps: 2500, rounds: 100, load_repeats: 20, instances: 500, sweep_runs: 64, sweep_repeats: 5 }
    };
    let wall = Instant::now();
    let ticks_start = cpu_ticks();
    let mut failures: Vec<String> = Vec::new();
    let case = the_case();
    let (_tmp, fmus) = package();

    // Warm-up: one run of each (page faults, lazy symbol binding, caches).
    let variants: [(&str, &str); 7] = [
        ("(a)", "native controller + native plant"),
        ("(b)", "controller FMU + native plant"),
        ("(c)", "controller FMU + plant FMU"),
        ("raw(b)", "raw fn pointers: controller FMU + native plant"),
        ("raw(c)", "raw fn pointers: controller FMU + plant FMU"),
        ("(b3)", "(b) with the FMI 3.0 controller FMU"),
        ("(c3)", "(c) with both FMUs in FMI 3.0"),
    ];
    let sample = |i: usize, steps: u64| -> Sample {
        match i {
            0 => run_system(&case, Src::Native, Src::Native, steps),
            1 => run_system(&case, Src::Native, Src::Fmu(&fmus.controller), steps),
            2 => run_system(&case, Src::Fmu(&fmus.plant), Src::Fmu(&fmus.controller), steps),
            3 => run_raw(&case, None, &fmus.controller, steps),
            4 => run_raw(&case, Some(&fmus.plant), &fmus.controller, steps),
            5 => run_system(&case, Src::Native, Src::Fmu(&fmus.controller3), steps),
            _ => run_system(&case, Src::Fmu(&fmus.plant3), Src::Fmu(&fmus.controller3), steps),
        }
    };
    for i in 0..variants.len() {
        sample(i, cfg.steps);
    }

    // FTT_BENCH_ONLY=<variant>: only that one, for a profiler (docs/benchmarks.md).
    if let Some(only) = std::env::var_os("FTT_BENCH_ONLY") {
        let only = only.to_string_lossy().to_string();
        if only == "iso" {
            let mut failures = Vec::new();
            isolated::report(&case, &fmus, &cfg, &mut failures);
            for f in &failures {
                eprintln!("FAILED: {f}");
            }
            std::process::exit(i32::from(!failures.is_empty()));
        }
        if only == "sweep" {
            let mut failures = Vec::new();
            let t = sweep_times(&fmus, &case, &cfg, &mut failures);
            println!(
                "sweep of {} runs: 1 thread {:.3} s, 2 threads {:.3} s, speed-up {:.2}x {failures:?}",
                cfg.sweep_runs,
                t[0],
                t[1],
                t[0] / t[1]
            );
            return;
        }
        if let Some(v) = only.strip_prefix("threads-") {
            let variant = ["a", "b", "c", "raw-b", "raw-c", "b3", "c3"]
                .iter()
                .position(|n| *n == v)
                .unwrap_or_else(|| panic!("FTT_BENCH_ONLY=threads-<a|b|c|raw-b|raw-c|b3|c3>"));
            // One variant on 1 thread, then on 2 at once (one system each):
            // whether one process scales, apart from the sweep's scheduling.
            // (a) does not: its native controller allocates every step, and
            // the counting allocator's counters are shared.
            for n in [1usize, 2] {
                let runs = cfg.rounds * 5;
                let start = Instant::now();
                std::thread::scope(|scope| {
                    for _ in 0..n {
                        scope.spawn(|| {
                            for _ in 0..runs {
                                sample(variant, cfg.steps);
                            }
                        });
                    }
                });
                let secs = start.elapsed().as_secs_f64();
                println!("{n} thread(s): {:.0} steps/s in total", (n * runs) as f64 * cfg.steps as f64 / secs);
            }
            return;
        }
        if only == "load" {
            let path = fmus.dir.join("GantryController.fmu");
            let runs = cfg.load_repeats * 20;
            let t: Vec<f64> = (0..runs)
                .map(|_| {
                    let start = Instant::now();
                    let f = Fmu::open(&path).unwrap_or_else(|e| panic!("open: {e}"));
                    drop(f.instantiate("x").unwrap_or_else(|e| panic!("instantiate: {e}")));
                    start.elapsed().as_secs_f64()
                })
                .collect();
            println!("GantryController open + instantiate: {:.3} ms (median of {runs})", median(t) * 1e3);
            return;
        }
        let i = ["a", "b", "c", "raw-b", "raw-c", "b3", "c3"].iter().position(|n| *n == only).unwrap_or_else(|| {
            panic!("FTT_BENCH_ONLY={only}: one of a, b, c, raw-b, raw-c, b3, c3, load, sweep, iso, threads-<a|b|c|raw-b|raw-c|b3|c3>")
        });
        let runs = cfg.rounds * 20;
        let t: Vec<f64> = (0..runs).map(|_| sample(i, cfg.steps).0).collect();
        println!(
            "{} {}: {:.0} steps/s (median of {runs} runs of {} steps)",
            variants[i].0,
            variants[i].1,
            cfg.steps as f64 / median(t),
            cfg.steps
        );
        return;
    }

    // Interleaved rounds, so that drift of the machine hits every variant alike.
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); variants.len()];
    let mut finals: Vec<(f64, f64)> = vec![(0.0, 0.0); variants.len()];
    for _ in 0..cfg.rounds {
        for (i, t) in times.iter_mut().enumerate() {
            let (secs, y, _) = sample(i, cfg.steps);
            t.push(secs);
            finals[i] = y;
        }
    }
    let rate: Vec<f64> = times.iter().map(|t| cfg.steps as f64 / median(t.clone())).collect();
    for (i, y) in finals.iter().enumerate() {
        if y != &finals[0] {
            failures
                .push(format!("{} ended at plant y = {y:?}, (a) at {:?}: not the same work", variants[i].0, finals[0]));
        }
    }

    // Master-side allocations per step: a run of 2n steps against one of n.
    let mut alloc_rows = Vec::new();
    let n = cfg.steps;
    for (i, (label, _)) in variants.iter().enumerate().filter(|(i, _)| [0, 1, 2, 5, 6].contains(i)) {
        let a = sample(i, n).2;
        let b = sample(i, 2 * n).2;
        let per_step = (b as f64 - a as f64) / n as f64;
        // (a) counts the native models too (they run in this process); (b)
        // and (c) count the master alone (plus the native plant of (b)).
        if b != a && i > 0 {
            failures.push(format!(
                "{label}: {per_step} master-side allocations per step when not recording ({a} in {n} steps, {b} in {})",
                2 * n
            ));
        }
        let what = if i == 0 { "master + native models" } else { "master" };
        alloc_rows.push((format!("{what}, {label} not recording"), per_step, a));
    }
    {
        let a = run_recording(&case, &fmus.controller, n).2;
        let b = run_recording(&case, &fmus.controller, 2 * n).2;
        alloc_rows.push((
            "master, (b) recording to a pre-sized MemoryRecorder".to_string(),
            (b as f64 - a as f64) / n as f64,
            a,
        ));
    }
    let recording_rate = {
        let t: Vec<f64> =
            (0..cfg.rounds.min(20)).map(|_| run_recording(&case, &fmus.controller, cfg.steps).0).collect();
        cfg.steps as f64 / median(t)
    };

    // (d) fmpy.
    let fmpy = fmpy_loop(&fmus.dir, &case, cfg.steps, if quick { 1 } else { 5 });
    if let Ok((_, y)) = &fmpy {
        let d = ((y.0 - finals[2].0).abs()).max((y.1 - finals[2].1).abs());
        if d > 1e-12 * finals[2].0.abs().max(finals[2].1.abs()).max(1e-300) {
            failures.push(format!("(d) fmpy ended at plant y = {y:?}, (c) at {:?}", finals[2]));
        }
    }

    // Load time: open (unzip, parse the XML, dlopen, resolve) and instantiate.
    let mut load = Vec::new();
    for (id, path) in [
        ("GantryController", fmus.dir.join("GantryController.fmu")),
        ("GantryDiscretePlant", fmus.dir.join("GantryDiscretePlant.fmu")),
    ] {
        let mut open_t = Vec::new();
        let mut inst_t = Vec::new();
        for _ in 0..cfg.load_repeats {
            let start = Instant::now();
            let f = Fmu::open(&path).unwrap_or_else(|e| panic!("open {id}: {e}"));
            open_t.push(start.elapsed().as_secs_f64());
            let start = Instant::now();
            let i = f.instantiate("x").unwrap_or_else(|e| panic!("instantiate {id}: {e}"));
            inst_t.push(start.elapsed().as_secs_f64());
            drop(i);
        }
        load.push((id, median(open_t), median(inst_t)));
    }

    // Memory per initialized instance.
    let mut memory = Vec::new();
    for (label, which) in
        [("GantryController FMU", 0), ("GantryDiscretePlant FMU", 1), ("native controller + plant pair", 2)]
    {
        let make = |_: usize| -> Box<dyn std::any::Any> {
            match which {
                0 => {
                    let mut c = FmuComponent::new(&fmus.controller, "controller").expect("instantiate");
                    let mut p = NativeBlock::new("plant", case.plant.plant_kind());
                    configure(&case, &mut p, &mut c);
                    initialize_pair(&case, &mut p, &mut c, case.steps);
                    Box::new(c)
                }
                1 => {
                    let mut p = FmuComponent::new(&fmus.plant, "plant").expect("instantiate");
                    let mut c = NativeBlock::new(
                        "controller",
                        case.plant.controller_kind().expect("the paper's plants are registered"),
                    );
                    configure(&case, &mut p, &mut c);
                    initialize_pair(&case, &mut p, &mut c, case.steps);
                    Box::new(p)
                }
                _ => {
                    let mut p = NativeBlock::new("plant", case.plant.plant_kind());
                    let mut c = NativeBlock::new(
                        "controller",
                        case.plant.controller_kind().expect("the paper's plants are registered"),
                    );
                    configure(&case, &mut p, &mut c);
                    initialize_pair(&case, &mut p, &mut c, case.steps);
                    Box::new((p, c))
                }
            }
        };
        drop(make(0));
        let (rss0, heap0, bytes0) = (rss_bytes(), heap_in_use(), ALLOC_BYTES.load(Ordering::Relaxed));
        let kept: Vec<_> = (0..cfg.instances).map(make).collect();
        let (rss1, heap1, bytes1) = (rss_bytes(), heap_in_use(), ALLOC_BYTES.load(Ordering::Relaxed));
        let per = |a: Option<u64>, b: Option<u64>| a.zip(b).map(|(a, b)| (b as f64 - a as f64) / cfg.instances as f64);
        memory.push((label, per(rss0, rss1), per(heap0, heap1), (bytes1 - bytes0) as f64 / cfg.instances as f64));
        drop(kept);
    }

    // Sweep: the same runs on a pool of 1 thread and of 2.
    let before_sweep = cpu_ticks();
    let sweep_time = sweep_times(&fmus, &case, &cfg, &mut failures);
    let sweep_share = others_share(before_sweep, cpu_ticks());
    let speedup = sweep_time[0] / sweep_time[1];

    // Whole-process allocations per step (valgrind), full mode only.
    let whole = if quick {
        Err("skipped in quick mode".to_string())
    } else {
        match Command::new("valgrind").arg("--version").output() {
            Ok(o) if o.status.success() => valgrind_allocs_per_step(&fmus.dir, 1000, 3000),
            _ => Err("valgrind not found".into()),
        }
    };

    // ------------------------------------------------------------- report
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(["variant", "what", "steps/s", "ns/step"]);
    for (i, (label, what)) in variants.iter().enumerate() {
        t.add_row([label.to_string(), what.to_string(), format!("{:.0}", rate[i]), format!("{:.1}", 1e9 / rate[i])]);
    }
    t.add_row([
        "(b)+rec".to_string(),
        "(b) recording 5 columns to memory".to_string(),
        format!("{recording_rate:.0}"),
        format!("{:.1}", 1e9 / recording_rate),
    ]);
    match &fmpy {
        Ok((r, _)) => t.add_row([
            "(d)".to_string(),
            "fmpy FMU2Slave: controller FMU + plant FMU".to_string(),
            format!("{r:.0}"),
            format!("{:.1}", 1e9 / r),
        ]),
        Err(e) => t.add_row(["(d)".to_string(), format!("fmpy: SKIPPED ({e})"), "-".into(), "-".into()]),
    };
    println!(
        "\nClosed loop {CASE}, {} steps per run, median of {} runs{}:",
        cfg.steps,
        cfg.rounds,
        if cfg.quick { " (QUICK)" } else { "" }
    );
    println!("{t}");

    let mut r = comfy_table::Table::new();
    r.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    r.set_header(["ratio", "value", "target", "met"]);
    let yes = |ok: bool| if ok { "yes" } else { "NO" }.to_string();
    let bb = rate[3] / rate[1];
    r.add_row(["raw(b) / (b): master overhead".to_string(), format!("{bb:.2}x"), "<= 1.5x".into(), yes(bb <= 1.5)]);
    let cc = rate[4] / rate[2];
    r.add_row(["raw(c) / (c)".to_string(), format!("{cc:.2}x"), "(info)".into(), "-".into()]);
    r.add_row(["(a) / (b)".to_string(), format!("{:.2}x", rate[0] / rate[1]), "(info)".into(), "-".into()]);
    // Time per step, FMI 3.0 over FMI 2.0, the same models and master.
    let c3 = rate[2] / rate[6];
    r.add_row([
        "FMI 3.0 / FMI 2.0 loop: time of (c3) / (c)".to_string(),
        format!("{c3:.3}x"),
        "<= 1.1x".into(),
        yes(c3 <= 1.1),
    ]);
    let b3 = rate[1] / rate[5];
    r.add_row([
        "FMI 3.0 / FMI 2.0 loop: time of (b3) / (b)".to_string(),
        format!("{b3:.3}x"),
        "<= 1.1x".into(),
        yes(b3 <= 1.1),
    ]);
    match &fmpy {
        Ok((d, _)) => {
            let bd = rate[1] / d;
            r.add_row(["(b) / (d) fmpy".to_string(), format!("{bd:.1}x"), ">= 100x".into(), yes(bd >= 100.0)]);
            r.add_row([
                "(c) / (d) fmpy (same FMUs)".to_string(),
                format!("{:.1}x", rate[2] / d),
                "(info)".into(),
                "-".into(),
            ]);
        }
        Err(_) => {
            r.add_row(["(b) / (d) fmpy".to_string(), "skipped".into(), ">= 100x".into(), "-".into()]);
        }
    }
    for (id, open, inst) in &load {
        let total = open + inst;
        r.add_row([
            format!("load {id}: open + instantiate"),
            format!("{:.2} ms ({:.2} + {:.3})", total * 1e3, open * 1e3, inst * 1e3),
            "< 5 ms".into(),
            yes(total < 5e-3),
        ]);
    }
    r.add_row([
        format!("sweep {} runs x {} steps: 1 thread / 2 threads", cfg.sweep_runs, cfg.steps),
        format!("{speedup:.2}x ({:.3} s / {:.3} s)", sweep_time[0], sweep_time[1]),
        ">= 1.8x".into(),
        yes(speedup >= 1.8),
    ]);
    println!("{r}");

    let mut a = comfy_table::Table::new();
    a.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    a.set_header(["allocations", "per step", "per run (fixed)"]);
    for (label, per_step, fixed) in &alloc_rows {
        a.add_row([format!("in-process (counting allocator): {label}"), format!("{per_step}"), format!("{fixed}")]);
    }
    match &whole {
        Ok(p) => a.add_row(["whole process (valgrind), (c) not recording".to_string(), format!("{p}"), "-".into()]),
        Err(e) => a.add_row(["whole process (valgrind)".to_string(), format!("skipped: {e}"), "-".into()]),
    };
    println!("{a}");

    let mut m = comfy_table::Table::new();
    m.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    m.set_header([
        "memory per initialized instance",
        "RSS",
        "heap in use (all allocators)",
        "master-side bytes allocated (gross)",
    ]);
    let kib = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.1} KiB", v / 1024.0));
    for (label, rss, heap, master) in &memory {
        m.add_row([format!("{label} (over {})", cfg.instances), kib(*rss), kib(*heap), kib(Some(*master))]);
    }
    println!("{m}");
    isolated::report(&case, &fmus, &cfg, &mut failures);
    println!("bench wall time {:.1} s", wall.elapsed().as_secs_f64());
    let share = others_share(ticks_start, cpu_ticks());
    println!(
        "CPU used by other processes during the bench: {} of the machine",
        share.map_or("unknown".into(), |x| format!("{:.0} %", x * 100.0))
    );
    if share.is_some_and(|x| x > 0.05) || sweep_share.is_some_and(|x| x > 0.05) {
        println!(
            "WARNING: other processes were busy ({} during the sweep): speeds are low and noisy, the 2-thread sweep most of all; rerun on an idle machine",
            sweep_share.map_or("unknown".into(), |x| format!("{:.0} %", x * 100.0))
        );
    }

    if !failures.is_empty() {
        for f in &failures {
            eprintln!("FAILED: {f}");
        }
        std::process::exit(1);
    }
}
