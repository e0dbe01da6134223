//! The hardening matrix of `hardening_import.rs`, `hardening_run.rs` and
//! `isolate.rs`, for FMI 3.0: the real `ftt run system.toml` on a bad FMI
//! 3.0 FMU (the stub of `fmus/fmi3_models.c`, `-DMODEL_STUB`, compiled here
//! with gcc and a knob) paired with the native `GantryDiscretePlant`
//! (`plant.y1 -> bad.u`, `bad.y -> plant.u1`, T = 0.1 ms, 10 steps).
//!
//! * An FMU that must not load (missing symbols, wrong instantiationToken,
//!   version or types, arrays whose sizes do not match) exits non-zero
//!   before any step, naming the component, the FMU file and what is wrong.
//! * A failure in the middle of a run exits non-zero naming the component,
//!   the function or variable and the step, and keeps every completed
//!   sample: a doStep from sample k that fails or never returns keeps rows
//!   0..=k, an output that is NaN or infinite at sample k rows 0..=k-1.
//! * Under isolation a crash or a hang of the FMU's process ends the run
//!   the same way, and a healthy isolated run records what the in-process
//!   run records, byte for byte.
//!
//! NEEDS GCC (see `support`).

#[macro_use]
mod support;
#[path = "support/fmi3_fmus.rs"]
mod fmi3_fmus;

use std::path::{Path, PathBuf};
use std::time::Duration;

use support::*;

/// The stub as `<dir>/bad.fmu`, built with `defines`, description edited.
fn stub(dir: &Path, defines: &[&str], edit: impl Fn(String) -> String) -> PathBuf {
    fmi3_fmus::build(dir, "bad", "Fmi3Stub", defines, edit)
}

/// `text` with `from` replaced by `to` once (a test bug if it is absent).
fn replaced(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "test bug: {from:?} not in the description");
    text.replacen(from, to, 1)
}

/// What a run left: the outcome and the CSV's k column (empty: no CSV).
struct Run {
    outcome: Outcome,
    steps: Vec<u64>,
    out: PathBuf,
    /// The folder `out` is in, if the run owns it.
    _dir: Option<tempfile::TempDir>,
}

/// Runs `system` with `cli` extra arguments into `<dir>/out`, with
/// `TMPDIR=<dir>/tmp` (an FMU that crashes or hangs in process leaves its
/// extraction folder there, not in the machine's temporary folder).
fn run(dir: &Path, system: &Path, cli: &[&str]) -> Run {
    let out = dir.join("out");
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).expect("mkdir tmp");
    let (s, o, t) = (system.display().to_string(), out.display().to_string(), tmp.display().to_string());
    let mut args = vec!["run", s.as_str(), "--out", o.as_str()];
    args.extend_from_slice(cli);
    let outcome = ftt_env(&args, &[("TMPDIR", t.as_str())], Duration::from_secs(60));
    let csv = out.join("system.csv");
    let steps = if csv.exists() { steps_in_csv(&csv) } else { Vec::new() };
    Run { outcome, steps, out, _dir: None }
}

/// The stub built with `defines` in the standard system (`experiment`
/// lines in `[experiment]`), run with `cli`.
fn run_stub(defines: &[&str], experiment: &str, cli: &[&str]) -> Run {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = stub(tmp.path(), defines, |x| x);
    let system = system_file(tmp.path(), &fmu, experiment);
    let r = run(tmp.path(), &system, cli);
    Run { _dir: Some(tmp), ..r }
}

/// Runs the stub (as [`run_stub`]) and asserts that it failed with every
/// one of `parts` in its message and kept the CSV rows `kept`.
fn stops(defines: &[&str], experiment: &str, cli: &[&str], parts: &[&str], kept: Vec<u64>) -> Run {
    let r = run_stub(defines, experiment, cli);
    r.outcome.assert_failed_with(parts);
    assert_eq!(r.steps, kept, "{defines:?} {cli:?}");
    r
}

fn upto(last: u64) -> Vec<u64> {
    (0..=last).collect()
}

/// Asserts a refusal before any step: the component, the FMU file and
/// `parts` named, no CSV written.
fn assert_refused(dir: &Path, fmu: &Path, system: &Path, parts: &[&str]) {
    let r = run(dir, system, &[]);
    let path = fmu.display().to_string();
    let mut all = vec!["component bad", path.as_str()];
    all.extend_from_slice(parts);
    r.outcome.assert_failed_with(&all);
    assert!(!r.out.join("system.csv").exists(), "no step may run on a refused FMU");
}

/// The stub with `defines` and an edited description must be refused.
fn refused(defines: &[&str], edit: impl Fn(String) -> String, parts: &[&str]) {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = stub(tmp.path(), defines, edit);
    let system = system_file(tmp.path(), &fmu, "");
    assert_refused(tmp.path(), &fmu, &system, parts);
}

// ------------------------------------------------------------ refused at load

#[test]
fn healthy_stub_runs_every_step() {
    let r = run_stub(&[], "", &[]);
    r.outcome.assert_ok("the healthy FMI 3.0 stub");
    assert_eq!(r.steps, upto(10));
    let (header, rows) = read_csv(&r.out.join("system.csv"));
    let count = header.iter().position(|h| h == "bad.count").expect("bad.count column");
    // count (Int32) is the number of completed doSteps: k itself.
    assert!(rows.iter().enumerate().all(|(k, row)| row[count] == k as f64), "{rows:?}");
}

#[test]
fn a_missing_get_float64_is_refused_at_load() {
    refused(&["OMIT_GET_FLOAT64"], |x| x, &["does not export fmi3GetFloat64", "(missing: fmi3GetFloat64)"]);
}

#[test]
fn a_missing_do_step_is_refused_at_load() {
    refused(&["OMIT_DO_STEP"], |x| x, &["does not export fmi3DoStep, needed for Co-Simulation"]);
}

#[test]
fn a_binary_of_another_fmi_version_is_refused() {
    refused(
        &["WRONG_VERSION"],
        |x| x,
        &[
            "fmi3GetVersion() of",
            "stub.so returned \"2.0\", expected \"3.0\" (the version modelDescription.xml declares)",
        ],
    );
}

#[test]
fn a_wrong_instantiation_token_is_refused() {
    refused(
        &["TOKEN=\"{another-build}\""],
        |x| x,
        &[
            "fmi3InstantiateCoSimulation(\"bad\") failed",
            "[bad] fmi3Error [logStatusError]: wrong instantiationToken {fmi3-hardening-stub}: this binary is {another-build}",
        ],
    );
}

#[test]
fn an_unsupported_fmi_version_is_refused() {
    refused(
        &[],
        |x| replaced(&x, "fmiVersion=\"3.0\"", "fmiVersion=\"3.1\""),
        &["modelDescription.xml: fmiVersion is \"3.1\"; only FMI 2.0 and FMI 3.0 are supported"],
    );
}

#[test]
fn an_fmi3_description_that_declares_fmi2_is_refused() {
    // Read as FMI 2.0, it lacks what every FMI 2.0 description has.
    refused(
        &[],
        |x| replaced(&x, "fmiVersion=\"3.0\"", "fmiVersion=\"2.0\""),
        &["modelDescription.xml: <fmiModelDescription> lacks the required attribute \"guid\""],
    );
}

#[test]
fn a_variable_of_a_type_the_binary_does_not_serve_fails_before_any_step() {
    // The description says count is a Float64 (read as a Real) or an Int8
    // (read as a typed signal); the binary serves an Int32.
    for (declared, call, function) in
        [("Float64", "fmi3GetFloat64(count)", "fmi3GetFloat64"), ("Int8", "get Int8 count (vr 4)", "fmi3GetInt8")]
    {
        let tmp = tempfile::tempdir().expect("tmp");
        let fmu = stub(tmp.path(), &[], |x| {
            replaced(
                &x,
                "<Int32 name=\"count\" valueReference=\"4\"",
                &format!("<{declared} name=\"count\" valueReference=\"4\""),
            )
        });
        let system = system_file(tmp.path(), &fmu, "");
        let r = run(tmp.path(), &system, &[]);
        r.outcome.assert_failed_with(&[
            &format!("step 0 (t = 0): bad: {call} failed at t = 0"),
            &format!("{function} returned fmi3Error"),
            &format!("{function}: variable 4 is of another type"),
            &format!("(component bad is the FMU {})", fmu.display()),
            "holds no samples",
        ]);
        assert_eq!(r.steps, Vec::<u64>::new(), "{declared}: not even sample 0 is complete");
    }
}

#[test]
fn a_connection_of_mismatched_types_is_refused() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = stub(tmp.path(), &[], |x| x);
    let system = system_file(tmp.path(), &fmu, "");
    let text = replaced(&std::fs::read_to_string(&system).expect("read"), "from = \"bad.y\"", "from = \"bad.count\"");
    std::fs::write(&system, text).expect("write");
    let r = run(tmp.path(), &system, &[]);
    r.outcome.assert_failed_with(&["cannot connect bad.count -> plant.u1: the types differ (Int32 -> Float64)"]);
    assert!(!r.out.join("system.csv").exists());
}

#[test]
fn an_input_declared_of_another_type_cannot_be_connected() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = stub(tmp.path(), &[], |x| {
        replaced(
            &x,
            "<Float64 name=\"u\" valueReference=\"1\" causality=\"input\" variability=\"continuous\" start=\"0\"/>",
            "<Int32 name=\"u\" valueReference=\"1\" causality=\"input\" variability=\"discrete\" start=\"0\"/>",
        )
    });
    let system = system_file(tmp.path(), &fmu, "");
    let r = run(tmp.path(), &system, &[]);
    r.outcome.assert_failed_with(&["cannot connect plant.y1 -> bad.u: the types differ (Float64 -> Int32)"]);
    assert!(!r.out.join("system.csv").exists());
}

// ---------------------------------------------------------------- array sizes

/// The array model (`Fmi3Arrays`, n = 3) alone, 10 steps of 0.1 s, with
/// an edited description and `params` lines in `[component.parameters]`.
fn arrays(edit: impl Fn(String) -> String, params: &str) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = fmi3_fmus::build(tmp.path(), "bad", "Fmi3Arrays", &[], edit);
    let system = tmp.path().join("system.toml");
    let text = format!(
        "[experiment]\nsteps = 10\nperiod = 0.1\n\n[[component]]\nname = \"bad\"\nfmu = \"{}\"\n[component.parameters]\n{params}\n",
        fmu.display()
    );
    std::fs::write(&system, text).expect("write system file");
    (tmp, fmu, system)
}

#[test]
fn the_array_model_runs_as_described() {
    let (tmp, _, system) = arrays(|x| x, "");
    let r = run(tmp.path(), &system, &[]);
    r.outcome.assert_ok("the array model");
    assert_eq!(r.steps, upto(10));
}

#[test]
fn a_start_list_shorter_than_its_structural_size_is_refused() {
    let (tmp, fmu, system) = arrays(
        |x| {
            replaced(
                &x,
                "start=\"1 2 3\"><Dimension valueReference=\"1\"/>",
                "start=\"1 2\"><Dimension valueReference=\"1\"/>",
            )
        },
        "",
    );
    assert_refused(
        tmp.path(),
        &fmu,
        &system,
        &["variable \"k\"", "start lists 2 values, but the array has 3 element(s) (n = 3)"],
    );
}

#[test]
fn a_start_list_that_does_not_fill_fixed_dimensions_is_refused() {
    let (tmp, fmu, system) = arrays(|x| replaced(&x, "start=\"1 2 3 4\">", "start=\"1 2 3\">"), "");
    assert_refused(
        tmp.path(),
        &fmu,
        &system,
        &["variable \"M\"", "start lists 3 values, but the array has 4 element(s) (2 x 2)"],
    );
}

#[test]
fn a_dimension_that_names_no_structural_parameter_is_refused() {
    let (tmp, fmu, system) = arrays(
        |x| {
            replaced(
                &x,
                "name=\"x0\" valueReference=\"3\" causality=\"parameter\" variability=\"fixed\" start=\"1\"><Dimension valueReference=\"1\"/>",
                "name=\"x0\" valueReference=\"3\" causality=\"parameter\" variability=\"fixed\" start=\"1\"><Dimension valueReference=\"8\"/>",
            )
        },
        "",
    );
    assert_refused(
        tmp.path(),
        &fmu,
        &system,
        &["variable \"x0\"", "valueReference=8 names \"total\", a Float64, not an integer structural parameter"],
    );
}

#[test]
fn a_structural_parameter_outside_its_bounds_is_refused() {
    let (tmp, _, system) = arrays(|x| x, "n = 9");
    let r = run(tmp.path(), &system, &[]);
    r.outcome.assert_failed_with(&["bad.n = 9 (in the system file): must be between 1 and 8 (as bad.fmu declares n)"]);
    assert!(!r.out.join("system.csv").exists());
}

// ------------------------------------------------------------ failing mid-run

#[test]
fn discard_in_do_step_stops_at_that_step() {
    stops(
        &["BAD=1"],
        "",
        &[],
        &[
            "step 5 (t = 0.0005): bad: fmi3DoStep failed at t = 0.0005",
            "fmi3DoStep returned fmi3Discard",
            "[bad] fmi3Discard [logEvents]: deliberate fmi3Discard in the step from sample 5",
            "bad.fmu",
            "the 6 samples k = 0..=5",
        ],
        upto(5),
    );
}

#[test]
fn error_in_do_step_stops_at_that_step() {
    stops(
        &["BAD=3"],
        "",
        &[],
        &[
            "step 5 (t = 0.0005): bad: fmi3DoStep failed at t = 0.0005",
            "fmi3DoStep returned fmi3Error",
            "[bad] fmi3Error [logStatusError]: deliberate fmi3Error in the step from sample 5",
            "bad.fmu",
            "the 6 samples k = 0..=5",
        ],
        upto(5),
    );
}

#[test]
fn a_call_out_of_order_refused_by_the_fmu_stops_the_run() {
    // The stub stays in Initialization Mode, so its first doStep is refused.
    stops(
        &["BAD=2"],
        "",
        &[],
        &[
            "step 0 (t = 0): bad: fmi3DoStep failed at t = 0",
            "fmi3DoStep returned fmi3Error",
            "fmi3DoStep is not allowed in InitializationMode",
            "bad.fmu",
            "the 1 samples k = 0..=0",
        ],
        upto(0),
    );
}

#[test]
fn nan_output_is_caught_on_transfer() {
    stops(
        &["BAD=4"],
        "",
        &[],
        &["step 5 (t = 0.0005): bad: output y is NaN at step 5", "bad.fmu", "the 5 samples k = 0..=4"],
        upto(4),
    );
}

#[test]
fn infinite_output_is_caught_on_transfer() {
    stops(
        &["BAD=5"],
        "scheme = \"jacobi\"",
        &[],
        &["step 5 (t = 0.0005): bad: output y is inf at step 5", "the 5 samples k = 0..=4"],
        upto(4),
    );
}

#[test]
fn nan_on_a_recorded_output_is_caught_by_the_probe() {
    // z is not connected, only recorded (every output is, by default).
    stops(
        &["BAD=9"],
        "",
        &[],
        &["step 5 (t = 0.0005): bad: output z is NaN at step 5", "the 5 samples k = 0..=4"],
        upto(4),
    );
}

#[test]
fn do_step_that_never_returns_is_stopped_by_the_step_timeout() {
    for (experiment, cli) in [("", &["--step-timeout", "0.5"][..]), ("step_timeout = 0.5", &[][..])] {
        let parts = [
            "step 5 (t = 0.0005): bad did not return from doStep within the step timeout of 0.5 s",
            "bad.fmu",
            "the 6 samples k = 0..=5",
        ];
        let r = stops(&["BAD=6"], experiment, cli, &parts, upto(5));
        assert!(r.outcome.elapsed < Duration::from_secs(20), "exited after {:?}", r.outcome.elapsed);
    }
}

// ------------------------------------------------------------------ isolation

/// The isolated counterpart of the in-process message's first line.
const ISOLATED_AT_5: &str = "bad: fmi3DoStep at step 5 (t = 0.0005 s): the FMU process";

#[test]
fn a_segfault_under_isolation_ends_the_run_with_every_sample_kept() {
    stops(
        &["BAD=7"],
        "",
        &["--isolate"],
        &[ISOLATED_AT_5, "died of SIGSEGV (signal 11", "bad.fmu", "the 6 samples k = 0..=5"],
        upto(5),
    );
}

#[test]
fn an_abort_under_isolation_ends_the_run_with_every_sample_kept() {
    stops(
        &["BAD=8"],
        "",
        &["--isolate"],
        &[ISOLATED_AT_5, "died of SIGABRT (signal 6", "bad.fmu", "the 6 samples k = 0..=5"],
        upto(5),
    );
}

#[test]
fn a_hang_under_isolation_is_killed_at_the_step_timeout() {
    let r = stops(
        &["BAD=6"],
        "",
        &["--isolate", "--step-timeout", "0.5"],
        &[
            ISOLATED_AT_5,
            "did not answer within the step timeout of 0.5 s and was killed",
            "bad.fmu",
            "the 6 samples k = 0..=5",
        ],
        upto(5),
    );
    assert!(r.outcome.elapsed < Duration::from_secs(20), "exited after {:?}", r.outcome.elapsed);
}

/// The standard system with `isolate = true` on component bad.
fn isolated_in_the_file(dir: &Path, fmu: &Path, experiment: &str) -> PathBuf {
    let system = system_file(dir, fmu, experiment);
    let text = replaced(
        &std::fs::read_to_string(&system).expect("read"),
        "name = \"bad\"\n",
        "name = \"bad\"\nisolate = true\n",
    );
    std::fs::write(&system, text).expect("write");
    system
}

#[test]
fn the_file_isolates_an_fmi3_component() {
    for (defines, experiment, says) in [
        ("BAD=7", "", "died of SIGSEGV (signal 11"),
        ("BAD=8", "", "died of SIGABRT (signal 6"),
        ("BAD=6", "step_timeout = 0.5", "did not answer within the step timeout of 0.5 s and was killed"),
    ] {
        let tmp = tempfile::tempdir().expect("tmp");
        let fmu = stub(tmp.path(), &[defines], |x| x);
        let system = isolated_in_the_file(tmp.path(), &fmu, experiment);
        let r = run(tmp.path(), &system, &[]);
        r.outcome.assert_failed_with(&[ISOLATED_AT_5, says, "the 6 samples k = 0..=5"]);
        assert_eq!(r.steps, upto(5), "{defines}");
    }
}

#[test]
fn a_segfault_in_process_is_a_real_crash() {
    // The knob must crash for real (the isolated tests rely on it): without
    // isolation ftt itself dies of the signal.
    let r = run_stub(&["BAD=7"], "", &[]);
    assert_eq!(r.outcome.code, None, "ftt should die of SIGSEGV:\n{}", r.outcome.stderr);
}

#[test]
fn an_isolated_healthy_run_records_exactly_what_the_in_process_run_records() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = stub(tmp.path(), &[], |x| x);
    let system = system_file(tmp.path(), &fmu, "");
    let (a, b, c) = (tmp.path().join("a"), tmp.path().join("b"), tmp.path().join("c"));
    ftt_run(&system, &a, &[]).assert_ok("in process");
    ftt_run(&system, &b, &["--isolate"]).assert_ok("--isolate");
    let in_file = isolated_in_the_file(tmp.path(), &fmu, "");
    ftt_run(&in_file, &c, &[]).assert_ok("isolate = true");
    let bytes = |dir: &Path| std::fs::read(dir.join("system.csv")).expect("csv");
    assert_eq!(steps_in_csv(&a.join("system.csv")), upto(10));
    assert!(bytes(&a) == bytes(&b), "--isolate changed the CSV");
    assert!(bytes(&a) == bytes(&c), "isolate = true changed the CSV");
}
