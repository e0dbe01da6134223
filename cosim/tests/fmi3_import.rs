//! FMI 3.0 FMUs through the importer and the master, against answers that
//! do not come from our code: the C test FMUs of `cosim/tests/fmus/`
//! (`fmi3_models.c`) step with their exact solutions (exp for the decay,
//! cos/sin for the oscillator, parabolas for the ball), so every sample of
//! a Co-Simulation run is compared to the closed form to round-off. Our
//! own FMI 3.0 FMUs are held to our FMI 2.0 ones: the same bytes of CSV on
//! every paper case.
//!
//! NEEDS GCC (see `support`).

#[macro_use]
mod support;
#[path = "support/fmi3_fmus.rs"]
mod fmi3_fmus;

use std::path::Path;

use cosim::import::{Causality, Dimension, FmiVersion, Fmu, ModelDescription, StepEnd, Value, ValueType, Variability};
use support::read_csv;

/// Writes `toml` as `<dir>/system.toml`, runs it through the library;
/// returns the run's output (or the error's text).
fn run(dir: &Path, toml: &str, overrides: &[(String, cosim::ParamValue)]) -> Result<cosim::run::RunOutput, String> {
    let file = dir.join("system.toml");
    std::fs::write(&file, toml).expect("write system");
    cosim::run::run_file(&file, &dir.join("out"), overrides)
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[i]).collect()
}

#[test]
fn every_description_parses_with_types_arrays_and_structure() {
    for name in ["Fmi3Decay", "Fmi3Oscillator", "Fmi3Ball", "Fmi3Stair", "Fmi3Arrays", "Fmi3Types", "Fmi3Stub"] {
        let d = ModelDescription::parse(&fmi3_fmus::description(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(d.fmi(), FmiVersion::Fmi3, "{name}");
    }
    let d = ModelDescription::parse(&fmi3_fmus::description("Fmi3Arrays")).expect("arrays");
    assert_eq!(d.instantiation_token(), "{fmi3-arrays}");
    let n = d.variable("n").expect("n");
    assert_eq!(
        (n.value_type, n.causality, n.start_value()),
        (ValueType::UInt64, Causality::StructuralParameter, Some(&Value::UInt64(3)))
    );
    let k = d.variable("k").expect("k");
    assert_eq!(k.dimensions, vec![Dimension::Variable(d.variable_index("n").expect("n"))]);
    assert_eq!(k.start.as_deref(), Some(&[Value::Float64(1.0), Value::Float64(2.0), Value::Float64(3.0)][..]));
    let m = d.variable("M").expect("M");
    assert_eq!(m.dimensions, vec![Dimension::Fixed(2), Dimension::Fixed(2)]);
    assert_eq!(d.default_size(d.variable_index("M").expect("M")), Some(4));
    assert_eq!(d.default_size(d.variable_index("x").expect("x")), Some(3), "sized by n's start");
    assert_eq!(d.extents(d.variable_index("x").expect("x"), &|_| Some(5)), Ok(vec![5]));
    // States: x (an array), its derivative der(x); default state vector 3.
    assert_eq!(d.continuous_states().len(), 1);
    assert_eq!(d.number_of_continuous_states(), 3);
    // y depends on the input u (direct feedthrough) and the state x.
    let y = d.variable_index("y").expect("y");
    assert_eq!(d.direct_inputs_of(y), Some(Some(&[d.variable_index("u").expect("u")][..])));

    let t = ModelDescription::parse(&fmi3_fmus::description("Fmi3Types")).expect("types");
    let mode = t.variable("p_enumeration").expect("enum");
    assert_eq!((mode.value_type, mode.declared_type.as_deref()), (ValueType::Enumeration, Some("Mode")));
    assert_eq!(t.type_definition("Mode").map(|m| m.items.last().map(|i| i.1)), Some(Some(9_000_000_000)));
    assert_eq!(t.variable("u_boolean").map(|v| v.variability), Some(Variability::Discrete), "FMI 3.0 default");
    assert_eq!(t.variable("u_float32").map(|v| v.variability), Some(Variability::Continuous));
    assert_eq!(t.variable("u_string").and_then(|v| v.start_value().cloned()), Some(Value::String(String::new())));

    let b = ModelDescription::parse(&fmi3_fmus::description("Fmi3Ball")).expect("ball");
    assert_eq!(b.number_of_event_indicators(), 1, "one <EventIndicator>");
    assert!(!b.model_exchange().expect("ME").needs_completed_integrator_step, "FMI 3.0 default: not needed");
}

#[test]
fn the_decay_steps_to_the_exact_solution_through_the_instance_api() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = Fmu::open(&fmi3_fmus::fmu(tmp.path(), "Fmi3Decay", &[])).expect("open");
    assert!(fmu.binary_path().to_string_lossy().contains(&fmi3_fmus::platform()), "FMI 3.0's platform folder");
    let mut i = fmu.instantiate("decay").expect("instantiate");
    assert_eq!(i.version(), FmiVersion::Fmi3);
    i.set_float64(&[3], &[0.5]).expect("k");
    i.setup_experiment(None, 0.0, Some(2.0)).expect("experiment kept for fmi3EnterInitializationMode");
    i.enter_initialization_mode().expect("enter");
    i.exit_initialization_mode().expect("exit");
    let h = 0.1;
    for k in 0..20 {
        let t = k as f64 * h;
        let mut x = [0.0];
        i.get_float64(&[1], &mut x).expect("x");
        let exact = (-0.5 * t).exp();
        assert!((x[0] - exact).abs() <= 1e-14, "t = {t}: {} vs {exact}", x[0]);
        assert_eq!(i.do_step(t, h, true).expect("step"), StepEnd::Completed);
    }
    // FMI 2.0 calls are refused by name.
    let e = i.get_boolean_status(cosim::import::StatusKind::Terminated).expect_err("FMI 2.0 only");
    assert!(e.to_string().contains("does not exist in FMI 3.0"), "{e}");
    // An out-of-order call is the FMU's error, with its message.
    let e = i.enter_initialization_mode().expect_err("in step mode");
    assert!(e.to_string().contains("fmi3EnterInitializationMode returned fmi3Error"), "{e}");
    assert!(e.to_string().contains("not allowed in StepMode"), "{e}");
}

#[test]
fn a_co_simulation_run_of_the_ball_follows_its_parabolas() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = fmi3_fmus::fmu(tmp.path(), "Fmi3Ball", &[]);
    let toml = format!(
        "[experiment]\nperiod = 0.01\nsteps = 200\n\n[[component]]\nname = \"ball\"\nfmu = \"{}\"\n",
        fmu.display()
    );
    let out = run(tmp.path(), &toml, &[]).expect("run");
    let (header, rows) = read_csv(&out.data);
    let (t, h, bounces) =
        (column(&header, &rows, "t"), column(&header, &rows, "ball.h"), column(&header, &rows, "ball.bounces"));
    // The exact ball: falls from 1 m, v := -0.7 v at each impact.
    let g: f64 = 9.81;
    let mut impacts = vec![(2.0 / g).sqrt()];
    let mut v = g * impacts[0];
    for _ in 0..8 {
        v *= 0.7;
        let last = *impacts.last().expect("an impact");
        impacts.push(last + 2.0 * v / g);
    }
    for (k, &tk) in t.iter().enumerate() {
        let n = impacts.iter().filter(|&&ti| ti <= tk + 1e-12).count();
        let exact = if n == 0 {
            1.0 - 0.5 * g * tk * tk
        } else {
            let v0 = g * impacts[0] * 0.7_f64.powi(n as i32);
            let dt = tk - impacts[n - 1];
            v0 * dt - 0.5 * g * dt * dt
        };
        assert!((h[k] - exact).abs() < 1e-12, "t = {tk}: h = {} vs {exact}", h[k]);
        assert_eq!(bounces[k], n as f64, "t = {tk}");
    }
}

/// `[[component]]` of `fmu` named `name`, with `extra` lines.
fn component(name: &str, fmu: &Path, extra: &str) -> String {
    format!("[[component]]\nname = \"{name}\"\nfmu = \"{}\"\n{extra}\n", fmu.display())
}

#[test]
fn model_exchange_runs_match_the_exact_solutions() {
    let tmp = tempfile::tempdir().expect("tmp");
    // Decay, k = 0.5: x = exp(-t / 2).
    let decay = fmi3_fmus::fmu(tmp.path(), "Fmi3Decay", &[]);
    let me = "interface = \"model-exchange\"\n[component.solver]\ntolerance = 1e-10";
    let toml = format!(
        "[experiment]\nperiod = 0.1\nsteps = 50\n\n{}[component.parameters]\nk = 0.5\n",
        component("decay", &decay, "interface = \"model-exchange\"\n[component.solver]\ntolerance = 1e-10\n")
    );
    let out = run(tmp.path(), &toml, &[]).expect("decay");
    let (header, rows) = read_csv(&out.data);
    for (t, x) in column(&header, &rows, "t").iter().zip(column(&header, &rows, "decay.x")) {
        assert!((x - (-0.5 * t).exp()).abs() < 1e-8, "t = {t}: {x}");
    }
    // Oscillator, w = 3, u = 1 held: x = 1/9 + (1 - 1/9) cos 3t.
    let osc = fmi3_fmus::fmu(tmp.path(), "Fmi3Oscillator", &[]);
    let toml = format!(
        "[experiment]\nperiod = 0.01\nsteps = 300\n\n{}[component.parameters]\nu = 1.0\n",
        component("osc", &osc, me)
    );
    // (the parameters table follows the solver table: TOML puts it under component)
    let toml = toml.replace("[component.solver]\ntolerance = 1e-10\n[component.parameters]", "[component.parameters]");
    let toml = format!("{toml}[component.solver]\ntolerance = 1e-10\n");
    let out = run(tmp.path(), &toml, &[]).expect("oscillator");
    let (header, rows) = read_csv(&out.data);
    for (t, x) in column(&header, &rows, "t").iter().zip(column(&header, &rows, "osc.x")) {
        let exact = 1.0 / 9.0 + (1.0 - 1.0 / 9.0) * (3.0 * t).cos();
        assert!((x - exact).abs() < 1e-7, "t = {t}: {x} vs {exact}");
    }
    // Ball: the same bounces as the exact Co-Simulation run.
    let ball = fmi3_fmus::fmu(tmp.path(), "Fmi3Ball", &[]);
    let runs: Vec<(Vec<String>, Vec<Vec<f64>>)> = ["", me]
        .iter()
        .map(|extra| {
            let toml = format!("[experiment]\nperiod = 0.01\nsteps = 200\n\n{}", component("ball", &ball, extra));
            read_csv(&run(tmp.path(), &toml, &[]).expect("ball").data)
        })
        .collect();
    let (cs, me_run) = (&runs[0], &runs[1]);
    let (h_cs, h_me) = (column(&cs.0, &cs.1, "ball.h"), column(&me_run.0, &me_run.1, "ball.h"));
    for (k, (a, b)) in h_cs.iter().zip(&h_me).enumerate() {
        assert!((a - b).abs() < 1e-6, "k = {k}: exact {a}, ME {b}");
    }
    assert_eq!(column(&cs.0, &cs.1, "ball.bounces"), column(&me_run.0, &me_run.1, "ball.bounces"));
}

#[test]
fn arrays_are_indexed_signals_sized_by_a_structural_parameter() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = fmi3_fmus::fmu(tmp.path(), "Fmi3Arrays", &[]);
    for interface in ["co-simulation", "model-exchange"] {
        // n = 4 (Configuration Mode) resizes k, x0, u, x, y; k from a TOML
        // array, u from --set as a list, one element of x0 by its name.
        let toml = format!(
            "[experiment]\nperiod = 0.1\nsteps = 10\n\n{}[component.parameters]\nn = 4\nk = [0.5, 1.0, 1.5, 2.0]\n\"x0[3]\" = 2.0\n\
             [component.solver]\ntolerance = 1e-10\n\n[record]\ny1 = \"a.y[1]\"\ny3 = \"a.y[3]\"\ny4 = \"a.y[4]\"\ntotal = \"a.total\"\nMu1 = \"a.Mu[1]\"\nMu2 = \"a.Mu[2]\"\n",
            component("a", &fmu, &format!("interface = \"{interface}\""))
        );
        let toml = if interface == "co-simulation" {
            toml.replace("[component.solver]\ntolerance = 1e-10\n", "")
        } else {
            toml
        };
        let set = vec![("a.u".to_string(), cosim::ParamValue::parse("1,2,0,0"))];
        let out = run(tmp.path(), &toml, &set).unwrap_or_else(|e| panic!("{interface}: {e}"));
        let (header, rows) = read_csv(&out.data);
        let t = column(&header, &rows, "t");
        let (y1, y3, y4, total) = (
            column(&header, &rows, "y1"),
            column(&header, &rows, "y3"),
            column(&header, &rows, "y4"),
            column(&header, &rows, "total"),
        );
        let tol = if interface == "co-simulation" { 1e-14 } else { 1e-8 };
        for k in 0..t.len() {
            let x = |i: usize, x0: f64| x0 * (-(0.5 * i as f64) * t[k]).exp();
            // y = x + u with u = (1, 2, 0, 0), x0 = (1, 1, 2, 1)
            let exact = [x(1, 1.0) + 1.0, x(2, 1.0) + 2.0, x(3, 2.0), x(4, 1.0)];
            assert!((y1[k] - exact[0]).abs() < tol, "{interface} t = {}: y1 {}", t[k], y1[k]);
            assert!((y3[k] - exact[2]).abs() < tol, "{interface}: y3 {} vs {}", y3[k], exact[2]);
            assert!((y4[k] - exact[3]).abs() < tol, "{interface}: y4 {} vs {}", y4[k], exact[3]);
            assert!((total[k] - exact.iter().sum::<f64>()).abs() < 4.0 * tol, "{interface}: total");
        }
        // M = [[1, 2], [3, 4]] row-major, times (u1, u2) = (1, 2).
        assert_eq!(column(&header, &rows, "Mu1")[0], 5.0);
        assert_eq!(column(&header, &rows, "Mu2")[0], 11.0);
    }
    // A list of the wrong length, an element past the size: refused before the run.
    let toml =
        format!("[experiment]\nperiod = 0.1\nsteps = 2\n\n{}[component.parameters]\nn = 2\n", component("a", &fmu, ""));
    let e = run(tmp.path(), &toml, &[("a.k".into(), cosim::ParamValue::parse("1,2,3"))]).expect_err("3 for 2");
    assert!(e.contains("3 values for an array of 2 elements"), "{e}");
    let e = run(tmp.path(), &toml, &[("a.k[3]".into(), cosim::ParamValue::Real(1.0))]).expect_err("no k[3] when n = 2");
    assert!(e.contains("has no parameter \"k[3]\"") && e.contains("k[1], k[2]"), "{e}");
}

/// (type suffix, TOML value, the CSV text it must read back as).
const EVERY_TYPE: &[(&str, &str, &str)] = &[
    ("float32", "0.1", "0.1"),
    ("float64", "1e-300", "1e-300"),
    ("int8", "-128", "-128"),
    ("uint8", "255", "255"),
    ("int16", "-32768", "-32768"),
    ("uint16", "65535", "65535"),
    ("int32", "-2147483648", "-2147483648"),
    ("uint32", "4294967295", "4294967295"),
    ("int64", "-9223372036854775808", "-9223372036854775808"),
    ("uint64", "\"18446744073709551615\"", "18446744073709551615"),
    ("boolean", "true", "1"),
    ("string", "\"a, \\\"quoted\\\" text\"", "\"a, \"\"quoted\"\" text\""),
    ("binary", "\"00ff10\"", "00ff10"),
    ("enumeration", "9000000000", "9000000000"),
];

#[test]
fn every_fmi3_type_crosses_a_connection_and_is_recorded_exactly() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = fmi3_fmus::fmu(tmp.path(), "Fmi3Types", &[]);
    let mut toml = String::from("[experiment]\nperiod = 0.1\nsteps = 3\n\n");
    let inputs: String = EVERY_TYPE.iter().map(|(t, v, _)| format!("u_{t} = {v}\n")).collect();
    let params: String = EVERY_TYPE.iter().map(|(t, v, _)| format!("p_{t} = {v}\n")).collect();
    toml.push_str(&component("a", &fmu, &format!("[component.parameters]\n{inputs}")));
    toml.push_str(&component("b", &fmu, &format!("[component.parameters]\n{params}")));
    for (t, _, _) in EVERY_TYPE {
        toml.push_str(&format!("[[connection]]\nfrom = \"a.y_{t}\"\nto = \"b.u_{t}\"\n"));
    }
    toml.push_str("[record]\n");
    for (t, _, _) in EVERY_TYPE {
        toml.push_str(&format!("y_{t} = \"b.y_{t}\"\nq_{t} = \"b.q_{t}\"\n"));
    }
    for format in ["csv", "arrow"] {
        let text = format!("{toml}\n[output]\nformat = \"{format}\"\n");
        let out = run(tmp.path(), &text, &[]).unwrap_or_else(|e| panic!("{format}: {e}"));
        if format == "csv" {
            let csv = std::fs::read_to_string(&out.data).expect("csv");
            let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
            // Parsed by CSV's rules (the String holds a comma).
            let mut reader = ::csv::Reader::from_path(&out.data).expect("csv reader");
            let rows: Vec<::csv::StringRecord> = reader.records().map(|r| r.expect("row")).collect();
            assert_eq!(rows.len(), 4);
            for (t, _, text) in EVERY_TYPE {
                let unquoted = text.trim_matches('"').replace("\"\"", "\"");
                for column in [format!("y_{t}"), format!("q_{t}")] {
                    let i = header.iter().position(|h| *h == column).expect("column");
                    for row in &rows {
                        assert_eq!(&row[i], unquoted, "{column}");
                    }
                }
                // The text form as written, quoting included.
                assert!(
                    csv.lines().nth(1).expect("row").contains(text),
                    "{t}: {text} in {}",
                    csv.lines().nth(1).unwrap_or("")
                );
            }
        } else {
            check_arrow(&out.data);
        }
    }
}

/// The Arrow file: each column in its own type, the values exact.
fn check_arrow(path: &Path) {
    use arrow_array::cast::AsArray;
    use arrow_array::types::*;
    use arrow_schema::DataType;
    let reader =
        arrow_ipc::reader::StreamReader::try_new(std::fs::File::open(path).expect("open"), None).expect("stream");
    let batch = reader.into_iter().next().expect("a batch").expect("whole");
    let col = |name: &str| batch.column_by_name(name).unwrap_or_else(|| panic!("no {name}")).clone();
    assert_eq!(col("y_float32").data_type(), &DataType::Float32);
    assert_eq!(col("y_float32").as_primitive::<Float32Type>().value(0), 0.1f32);
    assert_eq!(col("q_float64").as_primitive::<Float64Type>().value(0), 1e-300);
    assert_eq!(col("y_int8").as_primitive::<Int8Type>().value(0), i8::MIN);
    assert_eq!(col("y_uint8").as_primitive::<UInt8Type>().value(0), u8::MAX);
    assert_eq!(col("y_int16").as_primitive::<Int16Type>().value(0), i16::MIN);
    assert_eq!(col("y_uint16").as_primitive::<UInt16Type>().value(0), u16::MAX);
    assert_eq!(col("y_int32").as_primitive::<Int32Type>().value(0), i32::MIN);
    assert_eq!(col("y_uint32").as_primitive::<UInt32Type>().value(0), u32::MAX);
    assert_eq!(col("y_int64").as_primitive::<Int64Type>().value(0), i64::MIN);
    assert_eq!(col("y_uint64").as_primitive::<UInt64Type>().value(0), u64::MAX);
    assert!(col("y_boolean").as_boolean().value(0));
    assert_eq!(col("y_string").as_string::<i32>().value(0), "a, \"quoted\" text");
    assert_eq!(col("y_binary").as_binary::<i32>().value(0), &[0x00, 0xff, 0x10]);
    assert_eq!(col("q_enumeration").as_primitive::<Int64Type>().value(0), 9_000_000_000);
}

#[test]
fn connections_join_one_type_or_widen_without_loss() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = fmi3_fmus::fmu(tmp.path(), "Fmi3Types", &[]);
    let base =
        format!("[experiment]\nperiod = 0.1\nsteps = 2\n\n{}{}", component("a", &fmu, ""), component("b", &fmu, ""));
    let connect = |from: &str, to: &str| format!("{base}[[connection]]\nfrom = \"a.{from}\"\nto = \"b.{to}\"\n");
    // Widening: Int32 -> Int64, UInt8 -> Int16, Float32 -> Float64.
    for (from, to) in [("y_int32", "u_int64"), ("y_uint8", "u_int16"), ("y_float32", "u_float64")] {
        run(tmp.path(), &connect(from, to), &[]).unwrap_or_else(|e| panic!("{from} -> {to}: {e}"));
    }
    // Narrowing, signed into unsigned, integer into float, String into Binary: refused.
    for (from, to) in
        [("y_int64", "u_int32"), ("y_int8", "u_uint64"), ("y_int32", "u_float64"), ("y_string", "u_binary")]
    {
        let e = run(tmp.path(), &connect(from, to), &[]).expect_err("refused");
        assert!(e.contains(&format!("cannot connect a.{from} -> b.{to}: the types differ")), "{e}");
    }
}

#[test]
fn values_that_do_not_fit_their_type_are_refused_before_the_run() {
    let tmp = tempfile::tempdir().expect("tmp");
    let fmu = fmi3_fmus::fmu(tmp.path(), "Fmi3Types", &[]);
    let toml = format!("[experiment]\nperiod = 0.1\nsteps = 2\n\n{}", component("a", &fmu, ""));
    let set = |name: &str, v: &str| vec![(format!("a.{name}"), cosim::ParamValue::parse(v))];
    for (name, value, says) in [
        ("p_uint8", "256", "does not fit UInt8 (0 .. 255)"),
        ("p_int8", "-129", "does not fit Int8 (-128 .. 127)"),
        ("p_uint64", "-1", "does not fit UInt64"),
        ("p_float32", "1e39", "does not fit Float32"),
        ("p_int16", "1.5", "p_int16 is an Int16, so give a whole number"),
        ("p_boolean", "1", "p_boolean is a Boolean, so give true or false"),
        ("p_binary", "xyz", "p_binary is a Binary, so give its bytes in hexadecimal"),
    ] {
        let e = run(tmp.path(), &toml, &set(name, value)).expect_err(name);
        assert!(e.contains(says), "{name} = {value}: {e}");
    }
}

#[test]
fn inspect_shows_an_fmi3_fmus_types_arrays_and_structure() {
    let tmp = tempfile::tempdir().expect("tmp");
    let text = cosim::inspect::describe_file(&fmi3_fmus::fmu(tmp.path(), "Fmi3Arrays", &[])).expect("inspect");
    for line in text.lines() {
        assert!(line.chars().count() <= 100, "{line}\n{text}");
    }
    let row = |name: &str| {
        text.lines().find(|l| l.starts_with(&format!("│ {name} "))).unwrap_or_else(|| panic!("no row {name}:\n{text}"))
    };
    assert!(text.starts_with("Fmi3Arrays (FMI 3.0)"), "{text}");
    assert!(text.contains("instantiationToken {fmi3-arrays}"), "{text}");
    assert!(text.contains(&format!("loads binaries/{}/Fmi3Arrays.so", fmi3_fmus::platform())), "{text}");
    assert!(
        text.contains(
            "3 continuous state(s), 0 event indicator(s)\n    (counted at the structural parameters' start values)"
        ),
        "{text}"
    );
    assert!(row("n").contains("UInt64 (structural)") && row("n").contains("1 .. 8"), "{}", row("n"));
    assert!(row("k").contains("Float64[n]") && row("k").contains("1 2 3"), "{}", row("k"));
    assert!(row("M").contains("Float64[2,2]"), "{}", row("M"));
    // "depends on" lists the direct inputs (x, a state, is declared too but is no input).
    let depends_on = |name: &str| row(name).split('┆').nth(4).map(str::trim).unwrap_or("").to_string();
    assert_eq!(depends_on("y"), "u", "{}", row("y"));
    assert_eq!(depends_on("Mu"), "u", "{}", row("Mu"));
    let text = cosim::inspect::describe_file(&fmi3_fmus::fmu(tmp.path(), "Fmi3Types", &[])).expect("inspect");
    assert!(text.contains("│ p_uint64 "), "{text}");
    assert!(row_in(&text, "p_enumeration").contains("Enumeration"), "{text}");
}

fn row_in<'a>(text: &'a str, name: &str) -> &'a str {
    text.lines().find(|l| l.starts_with(&format!("│ {name} "))).unwrap_or("")
}

/// Every `.csv` of `dir`, by name, as bytes.
fn csv_files(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .expect("read out dir")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .map(|p| (p.file_name().unwrap_or_default().to_string_lossy().into_owned(), std::fs::read(&p).expect("csv")))
        .collect()
}

/// Our own FMUs in FMI 3.0 (packaged into `DIR/fmi3/`, as `ftt package`
/// writes them) give the trajectories of our FMI 2.0 ones bit for bit:
/// one export core, one master, only the C layer differs.
#[test]
fn our_fmi3_fmus_run_the_paper_cases_bit_for_bit_as_our_fmi2_ones() {
    use support::{fmu_dir, ftt, ok, s};
    let (fmi2, fmi3) = (fmu_dir().to_path_buf(), fmu_dir().join("fmi3"));
    for name in ["GantryController", "GantryContinuousPlant", "Example1Controller"] {
        let f = Fmu::open(&fmi3.join(format!("{name}.fmu"))).expect("fmi3 FMU");
        assert_eq!(f.description().fmi(), FmiVersion::Fmi3, "{name}");
        let f = Fmu::open(&fmi2.join(format!("{name}.fmu"))).expect("fmi2 FMU");
        assert_eq!(f.description().fmi(), FmiVersion::Fmi2, "{name}");
    }
    let tmp = tempfile::tempdir().expect("tmp");
    let long = std::time::Duration::from_secs(300);

    // Every paper case, controller FMU on the native plant, then controller
    // and plant both FMUs (`--plant-fmus`).
    for plants in [&[][..], &["--plant-fmus"][..]] {
        let (a, b) =
            (tmp.path().join(format!("paper2{}", plants.len())), tmp.path().join(format!("paper3{}", plants.len())));
        let paper = |dir: &Path, out: &Path| {
            let mut args =
                vec!["paper", "--fmus", dir.to_str().unwrap_or_default(), "--out", out.to_str().unwrap_or_default()];
            args.extend_from_slice(plants);
            ftt(&args, long)
        };
        ok(&paper(&fmi2, &a), &format!("ftt paper {plants:?} (FMI 2.0)"));
        ok(&paper(&fmi3, &b), &format!("ftt paper {plants:?} (FMI 3.0)"));
        let (a, b) = (csv_files(&a), csv_files(&b));
        assert_eq!(a.len(), cosim::paper::paper_cases().len(), "{:?}", a.keys());
        assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
        for (name, bytes) in &a {
            assert!(bytes == &b[name], "{name} {plants:?}: the FMI 3.0 run differs from the FMI 2.0 run");
        }
    }

    // A system file with controller and plant both FMUs (the continuous
    // stage with its own solver), the versions switched by the path only.
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("systems/gantry.toml"))
        .expect("gantry.toml");
    let text =
        text.replace("native = \"GantryContinuousPlant\"", "fmu = \"../../build/fmus/GantryContinuousPlant.fmu\"");
    let mut runs = Vec::new();
    for (tag, dir) in [("fmi2", &fmi2), ("fmi3", &fmi3)] {
        let system = tmp.path().join(format!("gantry_{tag}.toml"));
        std::fs::write(&system, text.replace("../../build/fmus", &s(dir))).expect("write system");
        let out = tmp.path().join(format!("out_{tag}"));
        ok(&support::ftt_run(&system, &out, &[]), &format!("ftt run ({tag})"));
        runs.push(std::fs::read(out.join(format!("gantry_{tag}.csv"))).expect("csv"));
    }
    let rows = String::from_utf8_lossy(&runs[0]).lines().count();
    assert_eq!(rows, 2502, "header + samples 0..=2500");
    assert!(runs[0] == runs[1], "gantry.toml with FMI 3.0 FMUs differs from FMI 2.0");
}

/// `ftt sweep` and `ftt robustness` take FMI 3.0 FMUs where they take
/// FMI 2.0 ones, and give the same numbers byte for byte.
#[test]
fn sweep_and_robustness_with_our_fmi3_fmus_equal_the_fmi2_runs() {
    use support::{fmu_dir, ftt, ok, s};
    let (fmi2, fmi3) = (fmu_dir().to_path_buf(), fmu_dir().join("fmi3"));
    let tmp = tempfile::tempdir().expect("tmp");
    let long = std::time::Duration::from_secs(300);
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("systems/gantry.toml"))
        .expect("gantry.toml");
    let mut sweeps = Vec::new();
    let mut studies = Vec::new();
    for (tag, dir) in [("fmi2", &fmi2), ("fmi3", &fmi3)] {
        let system = tmp.path().join(format!("gantry_{tag}.toml"));
        std::fs::write(&system, text.replace("../../build/fmus", &s(dir))).expect("write system");
        let out = tmp.path().join(format!("sweep_{tag}.csv"));
        let o = ftt(
            &["sweep", &s(&system), "--set", "controller.M=100,200", "--set", "controller.law=0,1", "--out", &s(&out)],
            long,
        );
        ok(&o, &format!("ftt sweep ({tag})"));
        sweeps.push(std::fs::read_to_string(&out).expect("sweep csv"));
        let rob = tmp.path().join(format!("robustness_{tag}"));
        ok(
            &ftt(&["robustness", "--fmus", &s(dir), "--runs", "2", "--out", &s(&rob)], long),
            &format!("ftt robustness ({tag})"),
        );
        studies.push(csv_files(&rob));
    }
    assert_eq!(sweeps[0].lines().count(), 5, "header + 4 runs:\n{}", sweeps[0]);
    // The sweep's rows name the system file, which differs: compare the rest.
    let strip = |t: &str| t.replace("gantry_fmi2", "gantry").replace("gantry_fmi3", "gantry");
    assert_eq!(strip(&sweeps[0]), strip(&sweeps[1]), "the sweep with FMI 3.0 FMUs differs");
    assert!(studies[0].len() >= 4, "{:?}", studies[0].keys());
    assert_eq!(studies[0], studies[1], "ftt robustness with the FMI 3.0 controller differs");
}
