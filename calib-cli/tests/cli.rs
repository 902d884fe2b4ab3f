//! End-to-end tests of the `calib` binary: every command, good and bad inputs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use calib::{JointVector, Kinematics, MdhChain};
use serde_json::Value;

const Q: [f64; 6] = [0.1, 0.9, -0.4, 0.3, 1.2, -0.7];

fn calib(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_calib"))
        .args(args)
        .output()
        .expect("run calib")
}

fn ok(args: &[&str]) -> String {
    let out = calib(args);
    assert!(
        out.status.success(),
        "calib {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 stdout")
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).expect("one JSON object on stdout")
}

/// Runs a command that must fail: exit code 1, one `error: ...` line on stderr, no panic.
fn fails(args: &[&str]) -> String {
    let out = calib(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "calib {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("warning: "))
        .collect();
    assert_eq!(lines.len(), 1, "one error line expected: {err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    lines[0].to_owned()
}

/// The shared data directory (`../shared` beside the workspace, or `$CALIB_SHARED_DIR`) when
/// every one of `files` (relative to it) exists; else `None` after printing "skipped: ../shared
/// not found", or, with `CALIB_REQUIRE_SHARED` set (as CI sets it), a failed test.
fn shared(files: &[&str]) -> Option<PathBuf> {
    let root = std::env::var_os("CALIB_SHARED_DIR").map_or_else(
        || PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared")),
        PathBuf::from,
    );
    if let Some(f) = files.iter().find(|f| !root.join(f).exists()) {
        assert!(
            std::env::var_os("CALIB_REQUIRE_SHARED").is_none(),
            "{} not found, and CALIB_REQUIRE_SHARED asks for the data",
            root.join(f).display()
        );
        println!("skipped: ../shared not found");
        return None;
    }
    Some(root)
}

fn p(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}

fn s(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

fn zu18_position(q: &[f64; 6]) -> [f64; 3] {
    let chain = MdhChain::<6, 32>::new(robots::jaka_zu18_paper()).expect("zu18");
    let v = chain.position(&JointVector::<6>::from_column_slice(q));
    [v.x, v.y, v.z]
}

fn close(a: &Value, b: &[f64], tol: f64) {
    let a: Vec<f64> = a
        .as_array()
        .expect("array")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol, "{a:?} vs {b:?}");
    }
}

/// Seeded joint configurations of the ZU18 inside its limits.
fn configs(n: usize, seed: u64) -> Vec<[f64; 6]> {
    let m = robots::jaka_zu18_paper();
    let mut rng = calib::rng::Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            core::array::from_fn(|i| rng.uniform(m.joints[i].limits[0], m.joints[i].limits[1]))
        })
        .collect()
}

/// Every subcommand's help, through the binary as users run it. The tests build it with debug
/// assertions, under which clap checks a command's definition when it builds the command, and
/// `--help` builds it (the unit test `cli_definition_is_valid` checks the whole definition at
/// once). The subcommands are read from `calib help`, so a new one is covered without editing
/// a list.
#[test]
fn every_subcommand_definition_is_valid() {
    if !cfg!(debug_assertions) {
        eprintln!("skipped: clap checks command definitions only with debug assertions");
        return;
    }
    let help = ok(&["help"]);
    let names: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .collect();
    assert!(names.len() >= 9 && names.contains(&"compensate"), "{help}");
    for name in names {
        let usage = ok(&[name, "--help"]);
        assert!(usage.contains(&format!("Usage: calib {name}")), "{usage}");
    }
}

#[test]
fn fk_matches_the_library() {
    let q = Q.map(|v| v.to_string()).join(",");
    let v = json(&["fk", "--robot", "jaka-zu18-paper", "--q", &q, "--json"]);
    close(&v["position_mm"], &zu18_position(&Q), 1e-9);
    let rot = v["rotation"].as_array().expect("rows");
    assert_eq!(rot.len(), 3);
    // Degrees give the same pose.
    let qd = Q.map(|v| v.to_degrees().to_string()).join(",");
    let w = json(&[
        "fk",
        "--robot",
        "jaka-zu18-paper",
        "--q",
        &qd,
        "--deg",
        "--json",
    ]);
    close(&w["position_mm"], &zu18_position(&Q), 1e-9);
    // `--tool` appends a tool point in the model's tool frame: 10 mm further along it.
    let t = json(&[
        "fk",
        "--robot",
        "jaka-zu18-paper",
        "--q",
        &q,
        "--tool",
        "0,0,10",
        "--json",
    ]);
    let d: f64 = (0..3)
        .map(|k| {
            let a = t["position_mm"][k].as_f64().unwrap() - v["position_mm"][k].as_f64().unwrap();
            a * a
        })
        .sum::<f64>()
        .sqrt();
    assert!((d - 10.0).abs() < 1e-9, "{d}");
    assert!(ok(&["fk", "--robot", "jaka-zu18-paper", "--q", &q]).contains("position:"));
}

#[test]
fn fk_bad_inputs() {
    let e = fails(&["fk", "--robot", "nope", "--q", "0"]);
    assert!(
        e.contains("unknown robot") && e.contains("jaka-zu18-paper"),
        "{e}"
    );
    let e = fails(&["fk", "--robot", "jaka-zu18-paper", "--q", "0,0,0"]);
    assert!(e.contains("3 values") && e.contains("6 joints"), "{e}");
    let e = fails(&["fk", "--mdh", "does/not/exist.toml", "--q", "0"]);
    assert!(
        e.contains("does/not/exist.toml") && e.contains("cannot read"),
        "{e}"
    );
    // Usage errors come from the parser with exit code 2.
    let out = calib(&["fk", "--q", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn export_mdh_round_trips_in_toml_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let q = Q.map(|v| v.to_string()).join(",");
    for name in ["zu18.toml", "zu18.json"] {
        let f = p(dir.path(), name);
        ok(&["export", "--robot", "jaka-zu18-paper", "--mdh", s(&f)]);
        let v = json(&["fk", "--mdh", s(&f), "--q", &q, "--json"]);
        close(&v["position_mm"], &zu18_position(&Q), 1e-9);
        // Re-export of the read model gives the same file.
        let g = p(dir.path(), &format!("again-{name}"));
        ok(&["export", "--model", s(&f), "--mdh", s(&g)]);
        assert_eq!(
            std::fs::read_to_string(&f).unwrap(),
            std::fs::read_to_string(&g).unwrap()
        );
    }
    let text = std::fs::read_to_string(p(dir.path(), "zu18.toml")).unwrap();
    assert!(
        text.contains("[units]") && text.contains("length = \"mm\""),
        "{text}"
    );
    assert!(text.contains("beta_placement = \"paper\""));
}

/// Composes the URDF written by `export --urdf` (origins and z axes) and compares the tool
/// point with the library's forward kinematics.
#[test]
fn export_urdf_reproduces_forward_kinematics() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    let dir = tempfile::tempdir().unwrap();
    let f = p(dir.path(), "zu18.urdf");
    ok(&["export", "--robot", "jaka-zu18-paper", "--urdf", s(&f)]);
    let text = std::fs::read_to_string(&f).unwrap();
    let attr = |el: &str, name: &str| -> Vec<f64> {
        let k = el.find(&format!("{name}=\"")).expect("attribute") + name.len() + 2;
        let end = el[k..].find('"').unwrap() + k;
        el[k..end]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let mut t = Isometry3::<f64>::identity();
    let mut j = 0;
    for chunk in text.split("<joint ").skip(1) {
        let o = &chunk[chunk.find("<origin").unwrap()..];
        let o = &o[..o.find("/>").unwrap()];
        let xyz = attr(o, "xyz");
        let rpy = attr(o, "rpy");
        t *= Isometry3::from_parts(
            Translation3::new(xyz[0] * 1000.0, xyz[1] * 1000.0, xyz[2] * 1000.0),
            UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
        );
        if chunk.contains("type=\"revolute\"") {
            t *= UnitQuaternion::from_axis_angle(&Vector3::z_axis(), Q[j]);
            j += 1;
        }
    }
    assert_eq!(j, 6);
    let want = zu18_position(&Q);
    let got = t.translation.vector;
    for k in 0..3 {
        assert!((got[k] - want[k]).abs() < 1e-9, "{got:?} vs {want:?}");
    }
}

/// A predefined robot keeps its joint names in what the CLI writes: JAKA's `joint_1` ..
/// `joint_6`, from the project's URDF (Zu 3) or the table's `joint_names` (Zu 18); a table
/// without names (UR10: `joint1` ..) writes none in the model file.
#[test]
fn predefined_robot_exports_carry_its_joint_names() {
    let dir = tempfile::tempdir().unwrap();
    let export = |robot: &str| {
        let (urdf, mdh) = (p(dir.path(), "out.urdf"), p(dir.path(), "out.toml"));
        ok(&[
            "export",
            "--robot",
            robot,
            "--urdf",
            s(&urdf),
            "--mdh",
            s(&mdh),
        ]);
        (
            std::fs::read_to_string(&urdf).unwrap(),
            std::fs::read_to_string(&mdh).unwrap(),
        )
    };
    for robot in ["jaka-zu3", "jaka-zu18"] {
        let (urdf, mdh) = export(robot);
        for i in 1..=6 {
            let name = format!("joint_{i}");
            assert!(urdf.contains(&format!("<joint name=\"{name}\"")), "{urdf}");
            assert!(mdh.contains(&format!("name = \"{name}\"")), "{mdh}");
        }
    }
    let (urdf, mdh) = export("ur10");
    assert!(urdf.contains("<joint name=\"joint1\""), "{urdf}");
    assert!(!mdh.contains("name = \"joint"), "{mdh}");
}

#[test]
fn export_writes_nothing_when_one_output_fails() {
    let dir = tempfile::tempdir().unwrap();
    let good = p(dir.path(), "ok.toml");
    let bad = p(dir.path(), "missing-dir/out.urdf");
    let e = fails(&[
        "export",
        "--robot",
        "jaka-zu18-paper",
        "--mdh",
        s(&good),
        "--urdf",
        s(&bad),
    ]);
    assert!(e.contains("out.urdf"), "{e}");
    assert!(!good.exists(), "no output when another output fails");
    // No temporary files left behind either.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

fn exported_zu18(dir: &Path) -> (PathBuf, String) {
    let f = p(dir, "zu18.toml");
    ok(&["export", "--robot", "jaka-zu18-paper", "--mdh", s(&f)]);
    let text = std::fs::read_to_string(&f).unwrap();
    (f, text)
}

#[test]
fn model_file_errors_name_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let (_, text) = exported_zu18(dir.path());
    let cases: [(&str, String, &str); 9] = [
        (
            "nan.toml",
            text.replacen("a = 510.0", "a = nan", 1),
            "row 3 (`joint_3`), key `a`",
        ),
        (
            "type.toml",
            text.replacen("type = \"revolute\"", "type = \"rotary\"", 1),
            "type.toml:22:8: unknown variant `rotary`, expected `revolute` or `prismatic`",
        ),
        ("unknown.toml", text.replacen("d = 0.0", "dd = 0.0", 1), ":"),
        (
            "string.toml",
            text.replacen("a = 510.0", "a = \"510\"", 1),
            ":",
        ),
        (
            "limits.toml",
            text.replacen("limits = [-175.0, 175.0]", "limits = [175.0, -175.0]", 1),
            "row 3 (`joint_3`), key `limits`",
        ),
        (
            "placement.toml",
            text.replacen("beta_placement = \"paper\"", "beta_placement = \"dh\"", 1),
            "unknown variant `dh`, expected `paper` or `hayati`",
        ),
        (
            "syntax.toml",
            text.replacen("\n[units]\n", "\n[units\n", 1),
            ":",
        ),
        // An array longer than its key takes is an error, not silently cut.
        (
            "long-limits.toml",
            text.replacen(
                "limits = [-175.0, 175.0]",
                "limits = [-175.0, 175.0, 9.0]",
                1,
            ),
            "invalid length 3, expected an array of 2 entries",
        ),
        (
            "long-xyz.toml",
            text.replacen("xyz = [0.0, 0.0, 15.0]", "xyz = [0.0, 0.0, 15.0, 99.0]", 1),
            "invalid length 4, expected an array of 3 entries",
        ),
    ];
    for (name, body, want) in cases {
        assert_ne!(body, text, "{name}: the edit applied");
        let f = p(dir.path(), name);
        std::fs::write(&f, body).unwrap();
        let e = fails(&["fk", "--mdh", s(&f), "--q", "0,0,0,0,0,0"]);
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
    }
    // TOML parse errors carry line and column.
    let e = fails(&[
        "fk",
        "--mdh",
        s(&p(dir.path(), "unknown.toml")),
        "--q",
        "0,0,0,0,0,0",
    ]);
    let pos = e.split(':').nth(2).unwrap_or("");
    assert!(pos.trim().parse::<usize>().is_ok(), "line number in {e}");
    // JSON errors too.
    let j = p(dir.path(), "bad.json");
    std::fs::write(&j, "{\"format\": \"calib-mdh\",\n \"version\": }").unwrap();
    let e = fails(&["fk", "--mdh", s(&j), "--q", "0"]);
    assert!(e.contains("bad.json:2:"), "{e}");
}

/// Writes a ZU18 measurement file in the style of a tracker export: `;`, decimal comma, CRLF,
/// a NUL byte, an unused text column; positions from the model with `a2` 0.5 mm longer.
fn tracker_csv(path: &Path, configs: &[[f64; 6]], a2_error: f64) {
    tracker_csv_in(path, configs, a2_error, None)
}

/// [`tracker_csv`] with the positions expressed in another frame (`base`: measurement frame to
/// robot base).
fn tracker_csv_in(path: &Path, configs: &[[f64; 6]], a2_error: f64, base: Option<calib::Pose6>) {
    let mut m = robots::jaka_zu18_paper();
    m.joints[2].a += a2_error;
    m.base = base;
    let fk = |q: &[f64; 6]| -> [f64; 3] {
        let q = JointVector::<6>::from_column_slice(q);
        let v = if m.base.is_some() {
            MdhChain::<6, 38>::new(m).unwrap().position(&q)
        } else {
            MdhChain::<6, 32>::new(m).unwrap().position(&q)
        };
        [v.x, v.y, v.z]
    };
    let mut out =
        String::from("stamp;q1;q2;q3;q4;q5;q6;measurement_x;measurement_y;measurement_z\r\n");
    for (k, q) in configs.iter().enumerate() {
        let mut cells = vec![format!("2,02011E+13 #{k}")];
        cells.extend(q.iter().map(|v| format!("{v:.15}")));
        cells.extend(fk(q).iter().map(|v| format!("{v:.12}")));
        out.push_str(&cells.join(";").replace('.', ","));
        out.push_str("\r\n");
    }
    let mut bytes = out.into_bytes();
    bytes.insert(30, 0);
    std::fs::write(path, bytes).unwrap();
}

fn model_with_a2(dir: &Path, a2: f64) -> PathBuf {
    let (_, text) = exported_zu18(dir);
    let f = p(dir, "calibrated.toml");
    std::fs::write(&f, text.replacen("a = 510.0", &format!("a = {a2:?}"), 1)).unwrap();
    f
}

#[test]
fn evaluate_tracker_style_file() {
    let dir = tempfile::tempdir().unwrap();
    let data = p(dir.path(), "meas.csv");
    tracker_csv(&data, &configs(25, 7), 0.5);
    let model = model_with_a2(dir.path(), 510.5);
    let v = json(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&data),
        "--robot",
        "jaka-zu18-paper",
        "--json",
    ]);
    assert_eq!(v["n"], 25);
    assert!(v["rms_mm"].as_f64().unwrap() < 1e-9, "{v}");
    let before = &v["before"];
    assert_eq!(before["n"], 25);
    let b = before["max_mm"].as_f64().unwrap();
    assert!(b > 0.05 && b <= 0.5 + 1e-9, "{before}");
    for key in ["rms_mm", "mean_mm", "max_mm"] {
        assert!(before[key].as_f64().is_some(), "{key}");
    }
    assert!(ok(&["evaluate", "--model", s(&model), "--data", s(&data)]).contains("RMS |d|"));
}

/// A JAKA robot's joint columns default to its joint names (`joint_1` ..) when the file has
/// them all, else to `q1` ..: a file with either header reads the same.
#[test]
fn jaka_joint_columns_default_to_the_joint_names_or_q() {
    let dir = tempfile::tempdir().unwrap();
    let plain = p(dir.path(), "plain.csv");
    tracker_csv(&plain, &configs(8, 5), 0.5);
    let text = std::fs::read_to_string(&plain).unwrap();
    let named = p(dir.path(), "named.csv");
    let header = "joint_1;joint_2;joint_3;joint_4;joint_5;joint_6";
    std::fs::write(&named, text.replacen("q1;q2;q3;q4;q5;q6", header, 1)).unwrap();
    // Only some of the names: the default is `q1` .., which the file lacks.
    let partly = p(dir.path(), "partly.csv");
    std::fs::write(&partly, text.replacen("q1;q2", "joint_1;joint_2", 1)).unwrap();
    let model = model_with_a2(dir.path(), 510.5);
    let eval = |f: &Path| {
        json(&[
            "evaluate",
            "--model",
            s(&model),
            "--data",
            s(f),
            "--robot",
            "jaka-zu18-paper",
            "--json",
        ])
    };
    let (a, b) = (eval(&plain), eval(&named));
    assert_eq!(a["n"], 8);
    assert_eq!(a, b);
    let e = fails(&["evaluate", "--model", s(&model), "--data", s(&partly)]);
    assert!(e.contains("no column `q1`"), "{e}");
}

/// The rest of what the reader takes (see `src/data.rs`): a UTF-8 byte-order mark, blank
/// lines, double-quoted cells and exponents with a decimal comma in used columns. The same
/// values spelled that way give the same result, to the bit, as the plain tracker file.
#[test]
fn evaluate_reads_bom_blank_lines_quotes_and_exponents() {
    let dir = tempfile::tempdir().unwrap();
    let plain = p(dir.path(), "plain.csv");
    tracker_csv(&plain, &configs(8, 11), 0.5);
    let text = std::fs::read_to_string(&plain).unwrap();
    let mut spelled = String::from("\u{feff}");
    for (i, line) in text.split("\r\n").filter(|l| !l.is_empty()).enumerate() {
        if i == 0 {
            spelled.push_str(line);
            spelled.push_str("\r\n\r\n");
            continue;
        }
        let mut cells: Vec<String> = line.split(';').map(String::from).collect();
        // q1 as an exponent (`-1,2345e-1`: the shortest form that reads back the same value),
        // q2 and the measured z quoted.
        let q1: f64 = cells[1].replace(',', ".").parse().unwrap();
        cells[1] = format!("{q1:e}").replace('.', ",");
        assert!(cells[1].contains('e'), "{}", cells[1]);
        for c in [2, 9] {
            cells[c] = format!("\"{}\"", cells[c]);
        }
        spelled.push_str(&cells.join(";"));
        spelled.push_str("\r\n\r\n");
    }
    let data = p(dir.path(), "spelled.csv");
    std::fs::write(&data, spelled).unwrap();
    let model = model_with_a2(dir.path(), 510.5);
    let eval = |f: &Path| json(&["evaluate", "--model", s(&model), "--data", s(f), "--json"]);
    let (a, b) = (eval(&plain), eval(&data));
    assert_eq!(a["n"], 8);
    assert_eq!(a, b);
    // A blank line still counts: an error names the line of the file, not the row.
    let bad = std::fs::read_to_string(&data)
        .unwrap()
        .replacen('"', "\"x", 1);
    let f = p(dir.path(), "bad.csv");
    std::fs::write(&f, bad).unwrap();
    let e = fails(&["evaluate", "--model", s(&model), "--data", s(&f)]);
    assert!(
        e.contains("bad.csv: line 3, column 3 (`q2`): not a number: `x"),
        "{e}"
    );
}

#[test]
fn evaluate_refit_base_registers_the_measurement_frame() {
    let dir = tempfile::tempdir().unwrap();
    let data = p(dir.path(), "tracker.csv");
    let base = calib::Pose6 {
        xyz: [2361.0, -1368.0, 119.0],
        rpy: [0.2, -0.1, 2.5],
    };
    tracker_csv_in(&data, &configs(30, 21), 0.5, Some(base));
    let model = model_with_a2(dir.path(), 510.5);
    let args = [
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&data),
        "--robot",
        "jaka-zu18-paper",
    ];
    // Without registration the frame offset is the error.
    let v = json(&[&args[..], &["--json"]].concat());
    assert!(v["rms_mm"].as_f64().unwrap() > 100.0, "{v}");
    let v = json(&[&args[..], &["--json", "--refit-base"]].concat());
    assert!(v["rms_mm"].as_f64().unwrap() < 1e-6, "{v}");
    // The nominal model is registered too: its error is that of the 0.5 mm on a2 (spread by the
    // fit), not the frame offset.
    assert_eq!(v["before"]["registered"], true);
    let b = v["before"]["max_mm"].as_f64().unwrap();
    assert!(b > 0.05 && b < 1.0, "{v}");
}

#[test]
fn evaluate_bad_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let data = p(dir.path(), "meas.csv");
    tracker_csv(&data, &configs(5, 3), 0.0);
    let model = model_with_a2(dir.path(), 510.0);
    let text = std::fs::read_to_string(&data).unwrap();
    let lines: Vec<&str> = text.split("\r\n").collect();
    let write = |name: &str, body: String| {
        let f = p(dir.path(), name);
        std::fs::write(&f, body).unwrap();
        f
    };
    let eval = |f: &Path| fails(&["evaluate", "--model", s(&model), "--data", s(f)]);

    let e = eval(&p(dir.path(), "missing.csv"));
    assert!(
        e.contains("missing.csv") && e.contains("cannot read"),
        "{e}"
    );

    let f = write("nocol.csv", text.replacen("q3", "q3x", 1));
    let e = eval(&f);
    assert!(
        e.contains("nocol.csv") && e.contains("no column `q3`"),
        "{e}"
    );

    let mut cells: Vec<String> = lines[3].split(';').map(String::from).collect();
    cells[4] = "abc".into();
    let f = write("text.csv", text.replacen(lines[3], &cells.join(";"), 1));
    let e = eval(&f);
    assert!(
        e.contains("text.csv: line 4, column 5 (`q4`): not a number: `abc`"),
        "{e}"
    );

    cells[4] = "NaN".into();
    let f = write("nan.csv", text.replacen(lines[3], &cells.join(";"), 1));
    let e = eval(&f);
    assert!(
        e.contains("nan.csv: line 4, column 5") && e.contains("NaN"),
        "{e}"
    );

    // Finite in the file, infinite in mm: named at its cell.
    let mut cells: Vec<String> = lines[3].split(';').map(String::from).collect();
    cells[9] = "1e306".into();
    let f = write("huge.csv", text.replacen(lines[3], &cells.join(";"), 1));
    let e = fails(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&f),
        "--length-unit",
        "m",
    ]);
    assert!(
        e.contains("huge.csv: line 4, column 10 (`measurement_z`): too large"),
        "{e}"
    );

    let f = write("dup.csv", format!("{text}{}\r\n", lines[2]));
    let e = eval(&f);
    assert!(e.contains("dup.csv: line 7: duplicate of line 3"), "{e}");

    let f = write(
        "ragged.csv",
        text.replacen(lines[2], &format!("{};1", lines[2]), 1),
    );
    let e = eval(&f);
    assert!(e.contains("ragged.csv: line 3: 11 cells"), "{e}");

    // A model for another robot than the nominal one given.
    let other = write(
        "other.toml",
        std::fs::read_to_string(&model)
            .unwrap()
            .replacen("beta = 0.0\n", "", 1),
    );
    let e = fails(&[
        "evaluate",
        "--model",
        s(&other),
        "--data",
        s(&data),
        "--robot",
        "jaka-zu18-paper",
    ]);
    assert!(
        e.contains("other.toml") && e.contains("another robot"),
        "{e}"
    );
}

#[test]
fn evaluate_warns_on_joints_outside_limits_and_repeats() {
    let dir = tempfile::tempdir().unwrap();
    let mut qs = configs(4, 11);
    qs[1][2] = 3.2; // joint 3 limit is 175 deg = 3.054 rad
    let data = p(dir.path(), "meas.csv");
    tracker_csv(&data, &qs, 0.0);
    let model = model_with_a2(dir.path(), 510.0);
    let out = calib(&["evaluate", "--model", s(&model), "--data", s(&data)]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning: ")
            && err.contains("line 3, column 4 (`q3`)")
            && err.contains("outside"),
        "{err}"
    );
    // The same joints measured again, another position: a warning, kept.
    let text = std::fs::read_to_string(&data).unwrap();
    let row = text.split("\r\n").nth(1).unwrap().to_owned();
    let mut cells: Vec<&str> = row.split(';').collect();
    cells[9] = "1,25";
    let f = p(dir.path(), "repeat.csv");
    std::fs::write(&f, format!("{text}{}\r\n", cells.join(";"))).unwrap();
    let out = calib(&["evaluate", "--model", s(&model), "--data", s(&f), "--json"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("same joint values as line 2"), "{err}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["n"], 5);
}

#[test]
fn redundancy_of_the_zu18() {
    let v = json(&["redundancy", "--robot", "jaka-zu18-paper", "--json"]);
    assert_eq!(v["parameters"], 32);
    assert_eq!(v["rank"], 22);
    assert_eq!(v["identifiable"].as_array().unwrap().len(), 22);
    assert_eq!(v["redundant"].as_array().unwrap().len(), 10);
    // The corrected beta placement identifies one more direction.
    let h = json(&[
        "redundancy",
        "--robot",
        "jaka-zu18-paper",
        "--beta",
        "hayati",
        "--json",
    ]);
    assert_eq!(h["rank"], 23);
    assert!(ok(&["redundancy", "--robot", "jaka-zu18-paper"]).contains("rank"));
}

/// Simulated training data of the robot `source` names (`["--robot", NAME]`, `["--urdf",
/// FILE]`, ...; preset errors, `--seed seed`) in `dir/train.csv`, and validation poses of the
/// same true robot (its `train.true.toml`, no further errors) in `dir/valid.csv`; returns both
/// paths and the JSON report of the first simulation.
fn simulate_train_valid(
    dir: &Path,
    source: &[&str],
    (poses, seed): (&str, &str),
    (valid_poses, valid_seed): (&str, &str),
    noise: Option<&str>,
) -> (PathBuf, PathBuf, Value) {
    let train = p(dir, "train.csv");
    let valid = p(dir, "valid.csv");
    let noise: Vec<&str> = noise.map_or(vec![], |n| vec!["--noise", n]);
    let mut args = [&["simulate"][..], source, &["--poses", poses]].concat();
    args.extend(&noise);
    args.extend(["--seed", seed, "--out", s(&train), "--json"]);
    let v = json(&args);
    let truth = p(dir, "train.true.toml");
    assert!(truth.exists());
    let mut args = vec!["simulate", "--mdh", s(&truth), "--poses", valid_poses];
    args.extend(&noise);
    args.extend([
        "--seed",
        valid_seed,
        "--length-error",
        "0",
        "--angle-error",
        "0",
        "--out",
        s(&valid),
    ]);
    ok(&args);
    (train, valid, v)
}

/// simulate -> identify (ridge and LS) -> evaluate -> export, on the ZU18.
#[test]
fn simulate_identify_evaluate_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let model = p(dir.path(), "cal.toml");
    // Validation poses of the same true robot (same error seed, other configurations are
    // drawn from seed + 1, so use the true model with zero preset errors).
    let (train, valid, v) = simulate_train_valid(
        dir.path(),
        &["--robot", "jaka-zu18-paper"],
        ("40", "3"),
        ("20", "99"),
        None,
    );
    assert_eq!(v["poses"], 40);
    let id = json(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&train),
        "--out",
        s(&model),
        "--json",
    ]);
    assert_eq!(id["method"], "ridge-cv");
    assert!(id["train_rms_mm"].as_f64().unwrap() < 1e-6, "{id}");
    let e = json(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&valid),
        "--json",
    ]);
    assert!(e["mean_mm"].as_f64().unwrap() < 1e-6, "{e}");
    assert!(e["before"]["mean_mm"].as_f64().unwrap() > 0.3, "{e}");
    // The model file carries the reports and reads back.
    let text = std::fs::read_to_string(&model).unwrap();
    for key in [
        "[identification]",
        "[identification.redundancy]",
        "[identification.cv]",
        "[nominal]",
    ] {
        assert!(text.contains(key), "{key}");
    }
    let again = p(dir.path(), "again.json");
    ok(&["export", "--model", s(&model), "--mdh", s(&again)]);
    let e2 = json(&[
        "evaluate",
        "--model",
        s(&again),
        "--data",
        s(&valid),
        "--json",
    ]);
    // Same model up to the rounding of the deg <-> rad conversion.
    let d = e["rms_mm"].as_f64().unwrap() - e2["rms_mm"].as_f64().unwrap();
    assert!(d.abs() < 1e-9, "{e} {e2}");
    // Least squares on all 32 parameters is refused (rank deficient); on the reduced set it
    // converges to the reduced model's floor.
    let e = fails(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&train),
        "--method",
        "ls",
        "--params",
        "all",
        "--out",
        s(&p(dir.path(), "ls-all.toml")),
    ]);
    assert!(
        e.contains("train.csv") && e.to_lowercase().contains("rank"),
        "{e}"
    );
    assert!(!p(dir.path(), "ls-all.toml").exists());
    let ls = json(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&train),
        "--method",
        "ls",
        "--out",
        s(&p(dir.path(), "ls.toml")),
        "--json",
    ]);
    assert_eq!(ls["estimated"], 22);
}

#[test]
fn identify_bad_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let data = p(dir.path(), "few.csv");
    ok(&[
        "simulate",
        "--robot",
        "jaka-zu18-paper",
        "--poses",
        "4",
        "--out",
        s(&data),
    ]);
    let out = p(dir.path(), "m.toml");
    let e = fails(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&data),
        "--method",
        "ls",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("few.csv"), "{e}");
    assert!(!out.exists(), "no model written on failure");
    let e = fails(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&data),
        "--train",
        "10",
        "--out",
        s(&out),
    ]);
    assert!(e.contains("--train 10") && e.contains("only 4"), "{e}");
    // Measurements of another robot (4 joint columns) for a 6-joint model.
    let other = p(dir.path(), "other.csv");
    std::fs::write(&other, "q1,q2,q3,q4,x,y,z\n0,0,0,0,1,2,3\n").unwrap();
    let e = fails(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&other),
        "--out",
        s(&out),
    ]);
    assert!(
        e.contains("other.csv") && e.contains("no column `q5`"),
        "{e}"
    );
}

/// `calib identify --json` of the worked example (base registration, tool point, 300 seeded
/// training poses) with `extra` options.
fn ur10_identify(urdf: &Path, data: &Path, model: &Path, extra: &[&str]) -> Value {
    let mut args = vec![
        "identify",
        "--urdf",
        s(urdf),
        "--base-link",
        "base_link",
        "--tip-link",
        "tool0",
        "--data",
        s(data),
        "--base",
        "identify",
        "--tool",
        "0,0,109",
        "--train",
        "300",
        "--seed",
        "1",
        "--out",
        s(model),
        "--json",
    ];
    args.extend(extra);
    json(&args)
}

/// The worked example of the README on the real UR10 tracker data (skipped without
/// `../shared`): base registration, tool position, 300 seeded training poses of Series B,
/// the remaining 1195 held out.
#[test]
fn ur10_series_b_worked_example() {
    let Some(shared) = shared(&[
        "datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv",
        "urdf/ur10.urdf",
    ]) else {
        return;
    };
    let data = shared
        .join("datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv");
    let urdf = shared.join("urdf/ur10.urdf");
    let dir = tempfile::tempdir().unwrap();
    let model = p(dir.path(), "ur10.toml");
    let report = p(dir.path(), "ur10-report");
    let v = ur10_identify(&urdf, &data, &model, &["--report", s(&report)]);
    let page = std::fs::read_to_string(report.join("report.html")).expect("report written");
    assert!(page.contains("1195") && page.contains("held-out poses"));
    let val = &v["validation"];
    assert_eq!(val["n"], 1195);
    // The fit's rank and the structural one are reported apart, and the model file's
    // redundancy section holds the structural one.
    let (rank, structural) = (
        v["rank"].as_u64().unwrap(),
        v["structural_rank"].as_u64().unwrap(),
    );
    println!("UR10 Series B: rank {rank}, structural rank {structural}");
    assert!(structural <= rank && structural > 20, "{v}");
    let saved = std::fs::read_to_string(&model).unwrap();
    assert!(saved.contains(&format!("rank = {structural}")), "{saved}");
    let after = val["rms_mm"].as_f64().unwrap();
    let before = val["before"]["rms_mm"].as_f64().unwrap();
    println!("UR10 Series B held-out RMS: before {before:.3} mm, after {after:.3} mm");
    assert!(after <= 0.46, "{after}");
    assert!((before - 2.92).abs() < 0.05, "{before}");
    // The calibrated model evaluates the same on the whole series, and exports as a URDF.
    let e = json(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&data),
        "--json",
    ]);
    assert!(e["rms_mm"].as_f64().unwrap() < 0.46, "{e}");
    assert!(
        (e["before"]["rms_mm"].as_f64().unwrap() - 2.92).abs() < 0.01,
        "{e}"
    );
    let u = p(dir.path(), "ur10_calibrated.urdf");
    ok(&["export", "--model", s(&model), "--urdf", s(&u)]);
    let text = std::fs::read_to_string(&u).unwrap();
    assert!(text.contains("shoulder_pan_joint") && text.contains("wrist_3_joint"));
    // The vendor's file with the calibration: tool point and measurement frame added.
    let v = json(&[
        "export",
        "--model",
        s(&model),
        "--urdf",
        s(&u),
        "--patch",
        s(&urdf),
        "--json",
    ]);
    assert!(v["patch"]["check_mm"].as_f64().unwrap() <= 1e-9, "{v}");
    assert_eq!(
        v["patch"]["added"].to_string(),
        r#"["calibrated_base","calibrated_tool"]"#
    );
    let text = std::fs::read_to_string(&u).unwrap();
    assert!(
        text.contains("<mesh filename=\"package://ur_description/meshes/ur10/visual/base.dae\"/>")
    );
}

/// identify -> compensate: the corrected commands put the calibrated (true) robot on the
/// nominal targets; the file keeps its other columns, delimiter and decimal comma.
#[test]
fn compensate_a_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let train = p(dir.path(), "train.csv");
    let model = p(dir.path(), "cal.toml");
    ok(&[
        "simulate",
        "--robot",
        "jaka-zu18-paper",
        "--poses",
        "40",
        "--out",
        s(&train),
    ]);
    ok(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&train),
        "--out",
        s(&model),
    ]);
    let qs = configs(6, 17);
    let traj = p(dir.path(), "traj.csv");
    tracker_csv(&traj, &qs, 0.0);
    let out = p(dir.path(), "corrected.csv");
    let v = json(&[
        "compensate",
        "--model",
        s(&model),
        "--data",
        s(&traj),
        "--out",
        s(&out),
        "--json",
    ]);
    assert_eq!(v["rows"], 6);
    assert!(v["max_residual_mm"].as_f64().unwrap() < 1e-9, "{v}");
    // Check with the library: the calibrated model at the corrected joints reaches the nominal
    // target.
    let truth = p(dir.path(), "train.true.toml");
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7);
    assert!(lines[0].starts_with("stamp;q1;"));
    for (k, line) in lines[1..].iter().enumerate() {
        let cells: Vec<&str> = line.split(';').collect();
        assert!(
            cells[0].starts_with("2,02011E+13"),
            "other columns kept: {line}"
        );
        let q: Vec<String> = cells[1..7].iter().map(|c| c.replace(',', ".")).collect();
        let fk = json(&["fk", "--mdh", s(&truth), "--q", &q.join(","), "--json"]);
        // Identified from noise-free data, the calibrated model is the true one to ~1e-9 mm.
        close(&fk["position_mm"], &zu18_position(&qs[k]), 1e-6);
    }
    // No nominal model known: a clear error, no output.
    let bare = p(dir.path(), "bare.toml");
    ok(&["export", "--robot", "jaka-zu18-paper", "--mdh", s(&bare)]);
    let out2 = p(dir.path(), "never.csv");
    let e = fails(&[
        "compensate",
        "--model",
        s(&bare),
        "--data",
        s(&traj),
        "--out",
        s(&out2),
    ]);
    assert!(e.contains("[nominal]"), "{e}");
    assert!(!out2.exists());
}

/// The paper's experiment: Table 3 runs in JSON and the SVG figures.
#[test]
fn demo_reproduces_the_paper_layout() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "figs");
    let v = json(&["demo", "--out", s(&out), "--json"]);
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 8);
    let run = |m: &str, p: &str, n: f64| {
        runs.iter()
            .find(|r| r["method"] == m && r["parameters"] == p && r["noise_mm"].as_f64() == Some(n))
            .unwrap()
            .clone()
    };
    assert_eq!(run("ls", "all", 0.0)["status"], "rank_deficient");
    let r = run("ridge", "all", 0.0);
    assert_eq!(r["status"], "ok");
    assert!(r["after"]["mean_mm"].as_f64().unwrap() <= 1e-10, "{r}");
    let b = r["before"]["mean_mm"].as_f64().unwrap();
    assert!(b > 1.0 && b < 2.0, "{r}");
    let n = run("ridge", "all", 0.02);
    assert!(n["after"]["mean_mm"].as_f64().unwrap() < 0.03, "{n}");
    for key in ["mean_mm", "max_mm", "rms_mm"] {
        assert!(
            run("ls", "reduced", 0.02)["after"][key].as_f64().is_some(),
            "{key}"
        );
    }
    let figs = v["figures"].as_array().unwrap();
    assert_eq!(figs.len(), 6);
    for f in figs {
        let text = std::fs::read_to_string(f.as_str().unwrap()).unwrap();
        assert!(text.starts_with("<svg") && text.contains("validation point"));
    }
}

/// Flange position (mm) of a predefined robot at `q`, from the library.
fn library_position<const N: usize, const P: usize>(
    info: &robots::RobotInfo,
    q: &[f64],
) -> Option<[f64; 3]> {
    let chain = MdhChain::<N, P>::new(info.model.get::<N>()?).ok()?;
    let v = chain.position(&JointVector::<N>::from_column_slice(q));
    Some([v.x, v.y, v.z])
}

#[test]
fn robots_lists_every_registered_robot() {
    let v = json(&["robots", "--json"]);
    let list = v["robots"].as_array().expect("list");
    assert_eq!(list.len(), robots::ROBOTS.len());
    for (row, info) in list.iter().zip(robots::ROBOTS) {
        assert_eq!(row["name"], info.name);
        assert_eq!(row["dof"], info.dof);
        assert_eq!(row["parameters"], info.param_count);
        assert_eq!(row["description"], info.description);
        assert_eq!(row["source"], info.source);
    }
    let zu18 = list
        .iter()
        .find(|r| r["name"] == "jaka-zu18-paper")
        .expect("zu18 listed");
    assert_eq!(zu18["dof"], 6);
    assert_eq!(zu18["parameters"], 32);
    let names: Vec<&str> = list.iter().filter_map(|r| r["name"].as_str()).collect();
    for name in [
        "jaka-zu3",
        "jaka-zu5",
        "jaka-zu7",
        "jaka-zu12",
        "jaka-zu18",
        "jaka-zu20",
        "jaka-zu30",
        "jaka-zu18-paper",
        "ur5e",
        "ur10",
        "panda",
        "iiwa14",
    ] {
        assert!(names.contains(&name), "{name} missing from {names:?}");
    }
    let text = ok(&["robots"]);
    assert!(
        robots::ROBOTS.iter().all(|r| text.contains(r.name)),
        "{text}"
    );
}

/// Every predefined robot goes through the (joints, parameters) dispatch of the commands:
/// `fk` gives the library's position, `redundancy` the macro's rank.
#[test]
fn every_command_size_dispatch_accepts_every_robot() {
    for info in robots::ROBOTS {
        // A configuration inside the limits: the middle of each joint's range.
        let q: Vec<f64> = match &info.model {
            robots::AnyModel::Dof6(m) => m
                .joints
                .iter()
                .map(|j| 0.5 * (j.limits[0] + j.limits[1]) + 0.1)
                .collect(),
            robots::AnyModel::Dof7(m) => m
                .joints
                .iter()
                .map(|j| 0.5 * (j.limits[0] + j.limits[1]) + 0.1)
                .collect(),
        };
        let qs = q.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
        let v = json(&["fk", "--robot", info.name, "--q", &qs, "--json"]);
        let expected =
            calib::with_joints!(info.dof, library_position(info, &q), None).expect("dispatched");
        close(&v["position_mm"], &expected, 1e-9);
        let r = json(&["redundancy", "--robot", info.name, "--json"]);
        assert_eq!(r["parameters"], info.param_count, "{}", info.name);
        let rank = r["rank"].as_u64().expect("rank") as usize;
        assert!(
            (20..info.param_count).contains(&rank),
            "{}: rank {rank}",
            info.name
        );
    }
}

/// simulate -> identify -> evaluate on a 7-joint robot (the Panda, 34 parameters).
#[test]
fn identify_a_seven_joint_robot() {
    let dir = tempfile::tempdir().unwrap();
    let model = p(dir.path(), "cal.toml");
    let (train, valid, v) = simulate_train_valid(
        dir.path(),
        &["--robot", "panda"],
        ("102", "5"),
        ("30", "77"),
        Some("0"),
    );
    assert_eq!(v["poses"], 102);
    let id = json(&[
        "identify",
        "--robot",
        "panda",
        "--data",
        s(&train),
        "--out",
        s(&model),
        "--json",
    ]);
    assert!(id["train_rms_mm"].as_f64().unwrap() < 1e-6, "{id}");
    let e = json(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&valid),
        "--json",
    ]);
    // Noise-free: the 30 other poses are reached to rounding (measured: ~1e-12 mm).
    assert!(e["max_mm"].as_f64().unwrap() < 1e-9, "{e}");
    assert!(e["before"]["mean_mm"].as_f64().unwrap() > 0.3, "{e}");
}

/// The first `n` joints of the exported ZU18 model, with its tool: a smaller arm.
fn first_joints(text: &str, n: usize) -> String {
    let (head, rest) = text.split_once("[[joint]]").expect("joints");
    let joints: Vec<&str> = rest.split("[[joint]]").collect();
    let last = joints[joints.len() - 1];
    let tool = &last[last.find("[tool]").expect("tool")..];
    let mut out = head.to_owned();
    for j in &joints[..n] {
        out.push_str("[[joint]]");
        out.push_str(j.split("[tool]").next().unwrap());
    }
    out.push_str(tool);
    out
}

#[test]
fn compensate_trajectory_edge_cases() {
    let dir = tempfile::tempdir().unwrap();
    // The nominal model as its own calibration (the nominal robot named by `--robot`).
    let (cal, text) = exported_zu18(dir.path());
    // A trajectory that comes back to its first point: accepted (only measurements must not
    // repeat a row).
    let mut qs = configs(3, 5);
    qs.push(qs[0]);
    let traj = p(dir.path(), "traj.csv");
    tracker_csv(&traj, &qs, 0.0);
    // `calib compensate --model MODEL --data DATA --out OUT --robot jaka-zu18-paper EXTRA...`
    let args = |model: &Path, data: &Path, out: &Path, extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = ["compensate", "--model", s(model), "--data", s(data)]
            .iter()
            .chain(&["--out", s(out), "--robot", "jaka-zu18-paper"])
            .map(|x| x.to_string())
            .collect();
        a.extend(extra.iter().map(|x| x.to_string()));
        a
    };
    let run = |a: Vec<String>, ok: bool| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        if ok {
            json(&a).to_string()
        } else {
            fails(&a)
        }
    };
    let out = p(dir.path(), "out.csv");
    let v = run(args(&cal, &traj, &out, &["--json"]), true);
    assert!(v.contains("\"rows\":4"), "{v}");
    // The output keeps the file's CRLF line ends.
    let written = std::fs::read(&out).unwrap();
    assert!(written.ends_with(b"\r\n") && !written.contains(&b'\0'));
    // A file that is not UTF-8 (here Latin-1: `\xfc` is u-umlaut) gets its other columns back
    // byte for byte.
    let latin = p(dir.path(), "latin.csv");
    let bytes = std::fs::read(&traj).unwrap();
    let at = bytes.windows(2).position(|w| w == b"#1").unwrap();
    let mut changed = bytes[..at].to_vec();
    changed.extend_from_slice(b"M\xfcller");
    changed.extend_from_slice(&bytes[at + 2..]);
    std::fs::write(&latin, &changed).unwrap();
    let latin_out = p(dir.path(), "latin-out.csv");
    run(args(&cal, &latin, &latin_out, &["--json"]), true);
    let written = std::fs::read(&latin_out).unwrap();
    assert!(
        written.windows(6).any(|w| w == b"M\xfcller"),
        "{}",
        String::from_utf8_lossy(&written)
    );
    // A joint column named twice would read two joints from it and write both back into it.
    let never = p(dir.path(), "never.csv");
    let twice = ["--joints", "q1,q1,q3,q4,q5,q6"];
    let e = run(args(&cal, &traj, &never, &twice), false);
    assert!(e.contains("--joints: column `q1` is named twice"), "{e}");
    // A missing column is reported at the header's line, after blank lines.
    let blank = p(dir.path(), "blank.csv");
    let body = std::fs::read_to_string(&traj).unwrap();
    std::fs::write(&blank, format!("\n\n{body}")).unwrap();
    let missing = ["--joints", "q1,q2,q3,q4,q5,qq"];
    let e = run(args(&cal, &blank, &never, &missing), false);
    assert!(e.contains("blank.csv: line 3: no column `qq`"), "{e}");
    // A full pose needs six joints: refused on a three-joint arm, before anything is read.
    let small = p(dir.path(), "small.toml");
    std::fs::write(&small, first_joints(&text, 3)).unwrap();
    let e = run(args(&small, &traj, &never, &["--pose"]), false);
    assert!(
        e.contains("--pose needs 6 or more joints") && e.contains("has 3"),
        "{e}"
    );
    assert!(!p(dir.path(), "never.csv").exists());
}

/// A calibrated theta offset that moves joints 2 and 3 past their limits at two rows planned
/// next to them (pose targets: the other joints cannot make up for a held one). Such rows no
/// longer abort the file by default: `--on-limit` decides what is written, and the rows are
/// reported either way.
#[test]
fn compensate_rows_that_cross_a_joint_limit() {
    let dir = tempfile::tempdir().unwrap();
    let (_, text) = exported_zu18(dir.path());
    // The real robot: theta2 0.5 deg and theta3 -0.5 deg off, so that compensation moves q2
    // by -0.5 deg and q3 by +0.5 deg.
    let j2 = "alpha = 90.0\ntheta = 0.0\nlimits = [-85.0, 265.0]";
    let j3 = "theta = 0.0\nbeta = 0.0\nlimits = [-175.0, 175.0]";
    assert!(text.contains(j2) && text.contains(j3));
    let cal_text = text
        .replacen(j2, &j2.replace("theta = 0.0", "theta = 0.5"), 1)
        .replacen(j3, &j3.replace("theta = 0.0", "theta = -0.5"), 1);
    let cal = p(dir.path(), "cal.toml");
    std::fs::write(&cal, cal_text).unwrap();
    // Degrees, rows on lines 2-6; line 3 has q2 0.2 deg above its lower limit, line 5 q3 0.1
    // deg below its upper one.
    let mut qs: Vec<[f64; 6]> = configs(5, 29)
        .iter()
        .map(|q| q.map(|v| (v.to_degrees() * 1e4).round() / 1e4))
        .collect();
    qs[1][1] = -84.8;
    qs[3][2] = 174.9;
    let mut csv = String::from("t,q1,q2,q3,q4,q5,q6\n");
    for (k, q) in qs.iter().enumerate() {
        let cells: Vec<String> = q.iter().map(|v| v.to_string()).collect();
        csv.push_str(&format!("{k},{}\n", cells.join(",")));
    }
    let traj = p(dir.path(), "traj.csv");
    std::fs::write(&traj, &csv).unwrap();
    let input: Vec<&str> = csv.lines().collect();
    let run = |out: &Path, extra: &[&str]| {
        let mut a = vec!["compensate", "--model", s(&cal), "--data", s(&traj)];
        a.extend(["--out", s(out), "--robot", "jaka-zu18-paper", "--pose"]);
        a.extend(["--joint-unit", "deg"]);
        a.extend(extra);
        a.into_iter().map(String::from).collect::<Vec<String>>()
    };
    let cells = |path: &Path, line: usize| -> Vec<f64> {
        let text = std::fs::read_to_string(path).unwrap();
        let l = text.lines().nth(line - 1).unwrap().to_owned();
        l.split(',').skip(1).map(|c| c.parse().unwrap()).collect()
    };
    let lower = (-85f64).to_radians();
    let upper = 175f64.to_radians();
    let line3 =
        "line 3: joint 2 (`joint_2`) at -1.4888 rad (-85.3 deg), below its lower limit -1.4835 rad (-85 deg)";
    let line5 =
        "line 5: joint 3 (`joint_3`) at 3.0613 rad (175.4 deg), above its upper limit 3.0543 rad (175 deg)";

    // The default: the nominal command, as the file has it, and a warning.
    let out = p(dir.path(), "keep.csv");
    let a = run(&out, &["--json"]);
    let o = calib(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(&format!(
            "traj.csv: the calibrated robot reaches the target of 2 rows only with a joint outside \
             its limits; wrote the nominal command (--on-limit keep): {line3}; {line5}\n"
        )),
        "{err}"
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rows"], 5);
    assert_eq!(v["limit_rows"], 2);
    let list = v["limit_crossings"].as_array().unwrap();
    assert_eq!(list.len(), 2, "{v}");
    let (a3, a5) = (&list[0], &list[1]);
    assert_eq!(
        (&a3["line"], &a3["joint"], &a3["unit"]),
        (&3.into(), &2.into(), &"rad".into())
    );
    assert_eq!(
        (&a5["line"], &a5["joint"], &a5["action"]),
        (&5.into(), &3.into(), &"keep".into())
    );
    let num = |x: &Value| x.as_f64().unwrap();
    assert!(
        (num(&a3["needed"]) - (-85.3f64).to_radians()).abs() < 1e-9,
        "{a3}"
    );
    assert_eq!(num(&a3["limit"]), lower);
    assert!(
        (num(&a5["needed"]) - 175.4f64.to_radians()).abs() < 1e-9,
        "{a5}"
    );
    assert_eq!(num(&a5["limit"]), upper);
    // What the nominal command misses by on the real robot: the offsets' effect (about
    // parallel axes, their rotations cancel).
    let keep_miss = num(&a3["residual_mm"]);
    assert!(keep_miss > 1.0, "{a3}");
    assert!(num(&a3["residual_rad"]) < 1e-6, "{a3}");
    let written = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = written.lines().collect();
    assert_eq!((lines[2], lines[4]), (input[2], input[4]));
    assert!(
        lines[1] != input[1] && lines[3] != input[3],
        "the other rows are compensated"
    );
    // The same without `--json`: the warning and a summary line.
    let a = run(&out, &[]);
    let o = calib(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("5 rows (pose target)")
            && stdout.contains("; 2 rows at a joint limit (--on-limit keep)"),
        "{stdout}"
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains(line5));

    // `clamp`: the crossing joint at its limit (written so that it reads back inside it), the
    // other joints as compensated.
    let clamped = p(dir.path(), "clamp.csv");
    let v = json(
        &run(&clamped, &["--on-limit", "clamp", "--json"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    let list = v["limit_crossings"].as_array().unwrap();
    assert_eq!(list.len(), 2, "{v}");
    assert!(list.iter().all(|c| c["action"] == "clamp"), "{v}");
    // Not nearer the target here: line 3 keeps 0.3 deg of joint 2's offset but no longer the
    // joint 3 offset that made up for part of it at the nominal command.
    let clamp_miss = num(&list[0]["residual_mm"]);
    assert!(clamp_miss > keep_miss, "{clamp_miss} vs {keep_miss}");
    for (c, short) in list.iter().zip([0.3f64, 0.4]) {
        assert!(
            (num(&c["residual_rad"]) - short.to_radians()).abs() < 1e-9,
            "{c}"
        );
    }
    let written = std::fs::read_to_string(&clamped).unwrap();
    let row3: Vec<&str> = written.lines().nth(2).unwrap().split(',').collect();
    let row5: Vec<&str> = written.lines().nth(4).unwrap().split(',').collect();
    assert_eq!((row3[2], row5[3]), ("-85", "175"), "{written}");
    // The other joints compensated: q2 0.5 deg down, q3 0.5 deg up, the rest as planned.
    let shift = [0.0, -0.5, 0.5, 0.0, 0.0, 0.0];
    for (line, joint) in [(3, 1), (5, 2)] {
        let got = cells(&clamped, line);
        for j in (0..6).filter(|&j| j != joint) {
            let want = qs[line - 2][j] + shift[j];
            assert!((got[j] - want).abs() < 1e-9, "line {line}: {got:?}");
        }
    }
    // Read back, the clamped rows are inside the limits: compensating them again reports
    // them at the limit instead of refusing the file.
    let again = p(dir.path(), "again.csv");
    let mut a = vec!["compensate", "--model", s(&cal), "--data", s(&clamped)];
    a.extend(["--out", s(&again), "--robot", "jaka-zu18-paper", "--pose"]);
    a.extend(["--joint-unit", "deg", "--json"]);
    assert_eq!(json(&a)["limit_rows"], 2);

    // `error`: the first such row, the joint and the value with its unit; nothing written.
    let never = p(dir.path(), "never.csv");
    let e = fails(
        &run(&never, &["--on-limit", "error"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert_eq!(
        e,
        format!(
            "error: {}: line 3: the calibrated robot reaches this row's target only with joint 2 \
             (`joint_2`) at -1.4888 rad (-85.3 deg), below its lower limit -1.4835 rad (-85 deg) (2 such rows in \
             this file; --on-limit keep writes the nominal command, clamp the limit)",
            s(&traj)
        )
    );
    assert!(!never.exists());
    // Four such rows: the warning shows three. The last is 5 deg from the folded-elbow
    // singularity, where the solve does not reach the tolerance: its values are marked.
    let many = p(dir.path(), "many.csv");
    std::fs::write(
        &many,
        "q1,q2,q3,q4,q5,q6\n10,20,30,40,50,60\n10,-84.8,30,40,50,60\n10,-84.9,30,40,50,60\n\
         10,-84.95,30,40,50,60\n10,20,174.9,40,50,60\n",
    )
    .unwrap();
    let mut a = vec!["compensate", "--model", s(&cal), "--data", s(&many)];
    a.extend(["--out", s(&never), "--robot", "jaka-zu18-paper", "--pose"]);
    a.extend(["--joint-unit", "deg", "--json"]);
    let o = calib(&a);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("target of 4 rows only")
            && err.contains("; line 5: ")
            && err.ends_with("; and 1 more\n"),
        "{err}"
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let list = v["limit_crossings"].as_array().unwrap();
    let converged: Vec<bool> = list
        .iter()
        .map(|c| c["converged"].as_bool().unwrap())
        .collect();
    assert_eq!(converged, [true, true, true, false], "{v}");
    let mut a = vec!["compensate", "--model", s(&cal), "--data", s(&many)];
    a.extend(["--out", s(&never), "--robot", "jaka-zu18-paper", "--pose"]);
    a.extend(["--joint-unit", "deg", "--on-limit", "error"]);
    std::fs::write(&many, "q1,q2,q3,q4,q5,q6\n10,20,174.9,40,50,60\n").unwrap();
    let e = fails(&a);
    assert!(
        e.contains("line 2: the calibrated robot reaches this row's target only with joint 3 (`joint_3`) at ")
            && e.contains(
                "above its upper limit 3.0543 rad (175 deg) (approximate: the compensation did not \
                 reach the tolerance; near a singularity?) (1 such row in this file;"
            ),
        "{e}"
    );
    std::fs::remove_file(&never).unwrap();
    // A nominal command outside the limits is an error in every mode, named the same way.
    let outside = p(dir.path(), "outside.csv");
    std::fs::write(&outside, csv.replacen("-84.8", "-85.5", 1)).unwrap();
    let mut a = vec!["compensate", "--model", s(&cal), "--data", s(&outside)];
    a.extend([
        "--out",
        s(&never),
        "--robot",
        "jaka-zu18-paper",
        "--joint-unit",
        "deg",
    ]);
    let e = fails(&a);
    assert!(
        e.ends_with(
            "outside.csv: line 3: the row's nominal command has joint 2 (`joint_2`) at -1.4923 \
             rad (-85.5 deg), below its lower limit -1.4835 rad (-85 deg); fix the trajectory or the model's \
             limits"
        ),
        "{e}"
    );
}

#[test]
fn closed_standard_output_ends_quietly() {
    // The reader goes away before the analysis prints its table (`calib ... | head`).
    let mut child = Command::new(env!("CARGO_BIN_EXE_calib"))
        .args(["redundancy", "--robot", "jaka-zu18-paper"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run calib");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn outputs_keep_permissions_and_follow_links() {
    let dir = tempfile::tempdir().unwrap();
    let export = |path: &Path| ok(&["export", "--robot", "jaka-zu18-paper", "--mdh", s(path)]);
    // A new file: the permissions of any newly created file, not a temporary file's 0600.
    let new = p(dir.path(), "new.toml");
    export(&new);
    let reference = p(dir.path(), "reference");
    std::fs::File::create(&reference).unwrap();
    let mode = |path: &Path| std::fs::metadata(path).unwrap().permissions();
    assert_eq!(mode(&new), mode(&reference));
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        // An existing file keeps its permissions.
        let kept = p(dir.path(), "kept.toml");
        std::fs::write(&kept, "old").unwrap();
        std::fs::set_permissions(&kept, std::fs::Permissions::from_mode(0o640)).unwrap();
        export(&kept);
        assert_eq!(mode(&kept).mode() & 0o777, 0o640);
        assert!(std::fs::read_to_string(&kept)
            .unwrap()
            .contains("calib-mdh"));
        // A link is written through: it stays a link, its file gets the output.
        let real = p(dir.path(), "real.toml");
        std::fs::write(&real, "old").unwrap();
        let link = p(dir.path(), "link.toml");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        export(&link);
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(std::fs::read_to_string(&real)
            .unwrap()
            .contains("calib-mdh"));
    }
    // A directory as an output: refused before anything is written.
    let sub = p(dir.path(), "sub");
    std::fs::create_dir(&sub).unwrap();
    let first = p(dir.path(), "first.toml");
    let e = fails(&[
        "export",
        "--robot",
        "jaka-zu18-paper",
        "--mdh",
        s(&first),
        "--urdf",
        s(&sub),
    ]);
    assert!(e.contains("is a directory"), "{e}");
    assert!(!first.exists());
}

#[test]
fn simulate_needs_finite_ranges_and_redundancy_samples_continuous_joints() {
    let dir = tempfile::tempdir().unwrap();
    let (_, text) = exported_zu18(dir.path());
    // Joint 1 continuous (no limits): the analysis samples one turn.
    let continuous = p(dir.path(), "continuous.toml");
    std::fs::write(
        &continuous,
        text.replacen(
            "limits = [-360.0, 360.0]",
            "limits = [\"-inf\", \"inf\"]",
            1,
        ),
    )
    .unwrap();
    let v = json(&["redundancy", "--mdh", s(&continuous), "--json"]);
    let reference = json(&["redundancy", "--robot", "jaka-zu18-paper", "--json"]);
    assert_eq!(v["rank"], reference["rank"], "{v}");
    assert_eq!(v["identifiable"], reference["identifiable"]);
    // Random configurations cannot be drawn from an infinite range, or from one whose width
    // overflows.
    let out = p(dir.path(), "sim.csv");
    let e = fails(&["simulate", "--mdh", s(&continuous), "--out", s(&out)]);
    assert!(
        e.contains("joint 1: limits") && e.contains("not a finite range"),
        "{e}"
    );
    // (In radians: a range in degrees shrinks in the conversion.)
    let huge = p(dir.path(), "huge.toml");
    let text = text.replacen("angle = \"deg\"", "angle = \"rad\"", 1);
    std::fs::write(
        &huge,
        text.replacen("limits = [-85.0, 265.0]", "limits = [-1.0e308, 1.0e308]", 1),
    )
    .unwrap();
    let e = fails(&["simulate", "--mdh", s(&huge), "--out", s(&out)]);
    assert!(e.contains("joint 2: limits"), "{e}");
    // Preset errors whose perturbed parameters would not be finite: named, in both commands.
    for (option, value) in [("--length-error", "1e308"), ("--angle-error", "NaN")] {
        let robot = ["simulate", "--robot", "jaka-zu18-paper", "--out", s(&out)];
        let e = fails(&[&robot[..], &[option, value]].concat());
        assert!(e.contains(option) && e.contains("must be from 0 to"), "{e}");
        let demo = ["demo", "--out", s(&out), option, value];
        let e = fails(&demo);
        assert!(e.contains(option), "{e}");
    }
    assert!(!out.exists());
}

/// A ZU18 measurement file (`q1..q6,x,y,z`) of the true robot `truth`, with joint values
/// multiplied by `q_scale` and positions by `p_scale` as they are written (a unit mistake).
fn csv_with_units(path: &Path, configs: &[[f64; 6]], q_scale: f64, p_scale: f64) {
    let mut out = String::from("q1,q2,q3,q4,q5,q6,x,y,z\n");
    for q in configs {
        let p = zu18_position(q);
        let mut cells: Vec<String> = q.iter().map(|v| format!("{:.15}", v * q_scale)).collect();
        cells.extend(p.iter().map(|v| format!("{:.12}", v * p_scale)));
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    std::fs::write(path, out).unwrap();
}

fn identify_args<'a>(data: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(data),
        "--out",
        s(out),
    ];
    args.extend(extra);
    args
}

/// The unit mistakes of a new user: each is refused with the likely cause and the option that
/// reads the file right, and no model file is written.
#[test]
fn unit_mistakes_are_refused_with_a_hint() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "m.toml");
    let poses = configs(40, 11);
    // Positions in metres, read as millimetres.
    let metres = p(dir.path(), "metres.csv");
    csv_with_units(&metres, &poses, 1.0, 1e-3);
    let e = fails(&identify_args(&metres, &out, &[]));
    assert!(
        e.contains("implausible data") && e.contains("did you mean `--length-unit m`?"),
        "{e}"
    );
    assert!(!out.exists());
    // The same with the base registered: the rigid fit cannot scale, the error stays.
    let e = fails(&identify_args(&metres, &out, &["--base", "identify"]));
    assert!(e.contains("`--length-unit m`"), "{e}");
    // Read right, it calibrates.
    let v = json(&identify_args(
        &metres,
        &out,
        &["--length-unit", "m", "--json"],
    ));
    assert!(v["train_rms_mm"].as_f64().unwrap() < 1e-6, "{v}");
    std::fs::remove_file(&out).unwrap();
    // Joint values in degrees, read as radians.
    let degrees = p(dir.path(), "degrees.csv");
    csv_with_units(&degrees, &poses, 180.0 / core::f64::consts::PI, 1.0);
    let out_cmd = calib(&identify_args(&degrees, &out, &[]));
    let err = String::from_utf8_lossy(&out_cmd.stderr);
    assert_eq!(out_cmd.status.code(), Some(1), "{err}");
    assert!(
        err.contains("outside the joint limits") && err.contains("`--joint-unit deg`"),
        "the limit warning hints: {err}"
    );
    let e = err.lines().find(|l| l.starts_with("error: ")).unwrap();
    assert!(
        e.contains("implausible data") && e.contains("did you mean `--joint-unit deg`?"),
        "{e}"
    );
    assert!(!out.exists());
    ok(&identify_args(&degrees, &out, &["--joint-unit", "deg"]));
    // fk without --deg.
    let out_cmd = calib(&[
        "fk",
        "--robot",
        "jaka-zu18-paper",
        "--q",
        "0,90,-30,45,120,-60",
    ]);
    assert!(out_cmd.status.success());
    let err = String::from_utf8_lossy(&out_cmd.stderr);
    assert!(
        err.contains("outside its limits") && err.contains("did you mean `--deg`?"),
        "{err}"
    );
}

/// Poses that cannot determine the model: too few, or all the same. Refused by ridge as by
/// least squares, unless the user accepts it, and then the output lists what stayed nominal.
#[test]
fn underdetermined_data_are_refused_or_reported() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "m.toml");
    // 5 poses: 15 equations for 22 identifiable parameters.
    let few = p(dir.path(), "few.csv");
    csv_with_units(&few, &configs(5, 12), 1.0, 1.0);
    let e = fails(&identify_args(&few, &out, &[]));
    assert!(
        e.contains("underdetermined: 5 poses give 15 equations for 22 identifiable parameters")
            && e.contains("--allow-underdetermined"),
        "{e}"
    );
    assert!(!out.exists());
    // Least squares has always needed 3 poses >= estimated parameters.
    let e = fails(&identify_args(&few, &out, &["--method", "ls"]));
    assert!(e.contains("5 poses given, at least 8 needed"), "{e}");
    assert!(!out.exists());
    let v = json(&identify_args(
        &few,
        &out,
        &["--allow-underdetermined", "--json"],
    ));
    let undetermined = v["undetermined"].as_array().unwrap();
    assert_eq!(undetermined.len(), 7, "{v}");
    let text = std::fs::read_to_string(&out).unwrap();
    let section = text.split("[identification]\n").nth(1).unwrap();
    assert!(
        section
            .split("\n[")
            .next()
            .unwrap()
            .contains("undetermined = ["),
        "{text}"
    );
    // 40 measurements at one configuration (the positions differ by up to 0.04 mm).
    let same = p(dir.path(), "same.csv");
    let q = configs(1, 13)[0];
    let p0 = zu18_position(&q);
    let mut csv = String::from("q1,q2,q3,q4,q5,q6,x,y,z\n");
    for k in 0..40 {
        let mut cells: Vec<String> = q.iter().map(|v| format!("{v:.15}")).collect();
        cells.extend(p0.iter().map(|v| format!("{:.12}", v + 0.001 * k as f64)));
        csv.push_str(&cells.join(","));
        csv.push('\n');
    }
    std::fs::write(&same, csv).unwrap();
    std::fs::remove_file(&out).unwrap();
    let e = fails(&identify_args(&same, &out, &[]));
    assert!(
        e.contains("the poses determine only 3 of 22 identifiable directions")
            && e.contains("cannot determine 19 parameters"),
        "{e}"
    );
    assert!(!out.exists());
}

/// Redundant parameters are reported as such: no standard error, listed in the JSON and the
/// model file.
#[test]
fn redundant_parameters_are_not_reported_as_identified() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "m.toml");
    let data = p(dir.path(), "d.csv");
    csv_with_units(&data, &configs(40, 14), 1.0, 1.0);
    let text = ok(&identify_args(&data, &out, &[]));
    let row = |name: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("{name} row: {text}"))
            .to_owned()
    };
    for name in ["d2", "d3", "d4", "rx_t"] {
        assert!(row(name).ends_with("redundant"), "{}", row(name));
    }
    assert!(!row("a2").contains("redundant"), "{}", row("a2"));
    assert!(text.contains("redundant: "), "{text}");
    let v = json(&identify_args(&data, &out, &["--json"]));
    let redundant: Vec<&str> = v["redundant"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert!(
        redundant.contains(&"d3") && !redundant.contains(&"a2"),
        "{v}"
    );
    let model = std::fs::read_to_string(&out).unwrap();
    let section = model.split("[identification]\n").nth(1).unwrap();
    let section = section.split("\n[").next().unwrap();
    assert!(section.contains("redundant = ["), "{model}");
    let errors = model
        .split("[identification.standard_errors]")
        .nth(1)
        .unwrap();
    let errors = errors.split("\n[").next().unwrap();
    assert!(
        errors.contains("a2 =") && !errors.contains("d3 ="),
        "{errors}"
    );
}

/// An `n`-joint serial arm as URDF text: revolute joints turning about z and y in turn,
/// 200 mm apart along z, each limited to +-170 deg.
fn chain_urdf(n: usize) -> String {
    let mut text = String::from("<robot name=\"chain\">\n  <link name=\"l0\"/>\n");
    for i in 1..=n {
        let axis = if i % 2 == 1 { "0 0 1" } else { "0 1 0" };
        let z = if i == 1 { 0.1 } else { 0.2 };
        text += &format!(
            "  <link name=\"l{i}\"/>\n  <joint name=\"j{i}\" type=\"revolute\">\n    \
             <parent link=\"l{}\"/><child link=\"l{i}\"/>\n    \
             <origin xyz=\"0.01 0 {z}\" rpy=\"0 0 0\"/><axis xyz=\"{axis}\"/>\n    \
             <limit lower=\"-2.967\" upper=\"2.967\" effort=\"1\" velocity=\"1\"/>\n  </joint>\n",
            i - 1
        );
    }
    text + "</robot>\n"
}

/// Eight joints (the largest count the command line has an instance for) through every
/// command that takes a robot; nine are refused with the supported range.
#[test]
fn an_eight_joint_urdf_runs_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = p(dir.path(), "eight.urdf");
    std::fs::write(&urdf, chain_urdf(8)).unwrap();
    let src = ["--urdf", s(&urdf)];
    let r = json(&[&["redundancy"][..], &src, &["--json"]].concat());
    let params = r["parameters"].as_u64().expect("parameters") as usize;
    // 8 joints without parallel neighbours (no beta), tool, no base.
    assert_eq!(params, 4 * 8 + 6, "{r}");
    let rank = r["rank"].as_u64().expect("rank") as usize;
    assert!((20..params).contains(&rank), "rank {rank}");
    assert_eq!(r["identifiable"].as_array().unwrap().len(), rank);
    let q = "0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8";
    let v = json(&[&["fk"][..], &src, &["--q", q, "--json"]].concat());
    assert_eq!(v["position_mm"].as_array().map(Vec::len), Some(3), "{v}");

    let (train, valid, _) =
        simulate_train_valid(dir.path(), &src, ("120", "3"), ("30", "4"), Some("0"));
    // A URDF source writes its joint names (an MDH file, the validation poses, q1..qN).
    let header = |f: &Path| {
        let t = std::fs::read_to_string(f).unwrap();
        t.lines().next().unwrap().to_owned()
    };
    let names: Vec<String> = (1..=8).map(|i| format!("j{i}")).collect();
    assert_eq!(header(&train), format!("{},x,y,z", names.join(",")));
    assert!(header(&valid).starts_with("q1,q2,"), "{}", header(&valid));
    let model = p(dir.path(), "cal.toml");
    for method in ["ridge-cv", "ls"] {
        let mut args = [&["identify"][..], &src].concat();
        args.extend(["--data", s(&train), "--out", s(&model), "--json"]);
        // (ls estimates the reduced set by default.)
        args.extend(["--method", method]);
        let id = json(&args);
        assert_eq!(id["parameters"], params, "{id}");
        let e = json(&[
            "evaluate",
            "--model",
            s(&model),
            "--data",
            s(&valid),
            "--json",
        ]);
        // Noise-free data: the validation poses are reached far below the 0.5 mm errors
        // (measured: ridge-cv 2e-13 mm; ls 2.2e-3 mm, the reduced set absorbing the errors
        // of the redundant parameters to first order only).
        assert!(e["rms_mm"].as_f64().unwrap() < 1e-2, "{method}: {e}");
        assert!(
            e["before"]["rms_mm"].as_f64().unwrap() > 0.1,
            "{method}: {e}"
        );
    }

    let nine = p(dir.path(), "nine.urdf");
    std::fs::write(&nine, chain_urdf(9)).unwrap();
    let e = fails(&["fk", "--urdf", s(&nine), "--q", "0,0,0,0,0,0,0,0,0"]);
    assert!(
        e.contains("9 joints is not supported") && e.contains("1 to 8 joints"),
        "{e}"
    );
    let e = fails(&["redundancy", "--urdf", s(&nine)]);
    assert!(e.contains("9 joints is not supported"), "{e}");
}

/// A robot without betas and without a base: its outputs name no such parameter.
#[test]
fn a_robot_without_beta_or_base_reports_none() {
    let dir = tempfile::tempdir().unwrap();
    let (_, text) = exported_zu18(dir.path());
    let plain = p(dir.path(), "plain.toml");
    let no_beta: String = text
        .lines()
        .filter(|l| !l.starts_with("beta ="))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&plain, no_beta).unwrap();
    // Names of parameters in output text (file comments, which describe the format, aside).
    let mentions = |out: &str| {
        out.lines()
            .filter(|l| !l.trim_start().starts_with('#'))
            .any(|l| l.contains("beta") && !l.contains("beta_placement") || l.contains("base"))
    };
    let r = ok(&["redundancy", "--mdh", s(&plain)]);
    assert!(!mentions(&r), "{r}");
    assert!(r.contains("30 parameters"), "{r}");
    let rj = ok(&["redundancy", "--mdh", s(&plain), "--json"]);
    assert!(!mentions(&rj), "{rj}");

    let train = p(dir.path(), "train.csv");
    ok(&[
        "simulate",
        "--mdh",
        s(&plain),
        "--poses",
        "60",
        "--seed",
        "5",
        "--out",
        s(&train),
    ]);
    let model = p(dir.path(), "cal.toml");
    for json_flag in [false, true] {
        let mut args = vec!["identify", "--mdh", s(&plain), "--data", s(&train)];
        args.extend(["--out", s(&model)]);
        if json_flag {
            args.push("--json");
        }
        let out = ok(&args);
        assert!(!mentions(&out), "{out}");
        let written = std::fs::read_to_string(&model).unwrap();
        assert!(!mentions(&written), "{written}");
    }
    let v = json(&[
        "identify",
        "--mdh",
        s(&plain),
        "--data",
        s(&train),
        "--out",
        s(&model),
        "--json",
    ]);
    assert_eq!(v["parameters"], 30, "{v}");
}

/// The library's reports of `robot` in the exact instance `(N, P)` on the poses of `csv`
/// (`q1..qN,x,y,z`, rad and mm): the redundancy analysis, the ridge (5 folds, seed 0) and
/// least squares on the identifiable set, as `identify` and `redundancy` run them by default.
fn exact_reports<const N: usize, const P: usize>(
    model: calib::MdhModel<N>,
    csv: &Path,
) -> [String; 3] {
    use calib::redundancy::{analyze, RedundancyOptions};
    use calib::{adaptive_ridge, least_squares, IterOptions, ParamSet, RidgeOptions, Sample};
    let chain = MdhChain::<N, P>::new(model).unwrap();
    assert_eq!(chain.param_count(), P);
    let samples: Vec<Sample<N>> = std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            let p = calib::nalgebra::Vector3::new(v[N], v[N + 1], v[N + 2]);
            Sample::new(JointVector::<N>::from_column_slice(&v[..N]), p)
        })
        .collect();
    let red = analyze::<N, P>(&model, &RedundancyOptions::default()).unwrap();
    let it = IterOptions::default();
    let ridge = RidgeOptions {
        folds: 5,
        seed: 0,
        ..RidgeOptions::default()
    };
    let ridge = adaptive_ridge(&chain, &samples, &ParamSet::All, &it, &ridge).unwrap();
    let kept: Vec<String> = red
        .names()
        .iter()
        .zip(&red.kept)
        .filter(|(_, k)| **k)
        .map(|(id, _)| id.to_string())
        .collect();
    let kept: Vec<&str> = kept.iter().map(String::as_str).collect();
    let set = ParamSet::only(chain.layout(), &kept).unwrap();
    let ls = least_squares(&chain, &samples, &set, &it).unwrap();
    [red.to_string(), ridge.to_string(), ls.to_string()]
}

/// The command line runs a robot in the instance of its joint count; its reports are those of
/// the library's exact instance, digit for digit: the ZU18 (6 joints, 32 parameters), the
/// Panda (7 joints, 34) and the UR10 with a base (6 joints, 38).
#[test]
fn commands_print_the_exact_instance_reports() {
    let dir = tempfile::tempdir().unwrap();
    // The UR10 with a base transform: its model file with a `[base]` table (mm, deg).
    let ur10 = p(dir.path(), "ur10_base.toml");
    ok(&["export", "--robot", "ur10", "--mdh", s(&ur10)]);
    let text = std::fs::read_to_string(&ur10).unwrap();
    let base = "\n[base]\nxyz = [1500.0, -700.0, 250.0]\nrpy = [10.0, -20.0, 30.0]\n";
    std::fs::write(&ur10, text + base).unwrap();
    let registry = |name: &str| robots::find(name).unwrap().model;
    let ur10_base = registry("ur10")
        .get::<6>()
        .unwrap()
        .with_base(calib::Pose6 {
            xyz: [1500.0, -700.0, 250.0],
            rpy: [
                10f64.to_radians(),
                (-20f64).to_radians(),
                30f64.to_radians(),
            ],
        });
    for robot in ["jaka-zu18-paper", "panda", "ur10 with base"] {
        let source = match robot {
            "ur10 with base" => ["--mdh", s(&ur10)],
            _ => ["--robot", robot],
        };
        let train = p(dir.path(), "train.csv");
        let args = ["--poses", "60", "--seed", "11", "--noise", "0.02"];
        ok(&[&["simulate"][..], &source, &args, &["--out", s(&train)]].concat());
        let [red, ridge, ls] = match robot {
            "panda" => exact_reports::<7, 34>(registry(robot).get().unwrap(), &train),
            "ur10 with base" => exact_reports::<6, 38>(ur10_base, &train),
            _ => exact_reports::<6, 32>(registry(robot).get().unwrap(), &train),
        };
        let cli_red = ok(&[&["redundancy"][..], &source].concat());
        assert_eq!(cli_red.trim_end(), red, "{robot}");
        let model = p(dir.path(), "cal.toml");
        for (method, exact) in [("ridge-cv", ridge), ("ls", ls)] {
            let args = ["--data", s(&train), "--method", method, "--out", s(&model)];
            let out = ok(&[&["identify"][..], &source, &args].concat());
            assert!(
                out.contains(&exact),
                "{robot} {method}:\n{out}\nexpected:\n{exact}"
            );
        }
    }
}

/// Joint compliance on the real UR10 (skipped without `../shared`): the same split as the
/// worked example, with `--compliance 2,3` and with `--compliance all`, whose wrist terms the
/// torque-range rule drops; the models evaluated on Series A (the grid, another set-up).
#[test]
fn ur10_compliance_on_series_a_and_b() {
    let Some(shared) = shared(&[
        "datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv",
        "datasets/ipa_ur10_laser_tracker/Series_A/measurements_grid.csv",
        "urdf/ur10.urdf",
    ]) else {
        return;
    };
    let (b, a) = (
        shared
            .join("datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv"),
        shared.join("datasets/ipa_ur10_laser_tracker/Series_A/measurements_grid.csv"),
    );
    let urdf = shared.join("urdf/ur10.urdf");
    let tmp = tempfile::tempdir().unwrap();
    let mut rms = Vec::new();
    for comp in ["none", "2,3", "all"] {
        let model = p(tmp.path(), &format!("ur10-{}.toml", comp.replace(',', "")));
        let extra: &[&str] = if comp == "none" {
            &[]
        } else {
            &["--compliance", comp]
        };
        let v = ur10_identify(&urdf, &b, &model, extra);
        let held_out = v["validation"]["rms_mm"].as_f64().unwrap();
        let e = json(&[
            "evaluate",
            "--model",
            s(&model),
            "--data",
            s(&a),
            "--refit-base",
            "--json",
        ]);
        let series_a = e["rms_mm"].as_f64().unwrap();
        println!("UR10 compliance {comp}: Series B held out {held_out:.4} mm, Series A {series_a:.4} mm, {}", v["compliance"]);
        if comp != "none" {
            let c = v["compliance"].as_array().unwrap();
            let names: Vec<&str> = c.iter().map(|c| c["name"].as_str().unwrap()).collect();
            assert_eq!(names, ["c2", "c3"], "{v}");
            for c in c {
                let value = c["rad_per_nm"].as_f64().unwrap();
                assert!((1e-6..1e-4).contains(&value), "{c}");
                assert!(c["std_error"].as_f64().unwrap() < value, "{c}");
            }
            let text = std::fs::read_to_string(&model).unwrap();
            assert!(
                text.contains("[compliance") && text.contains("c2 = "),
                "{text}"
            );
        }
        if comp == "all" {
            let dropped: Vec<u64> = v["compliance_dropped"]
                .as_array()
                .unwrap()
                .iter()
                .map(|d| d["joint"].as_u64().unwrap())
                .collect();
            assert_eq!(dropped, [1, 4, 5, 6], "{v}");
        }
        rms.push((held_out, series_a));
    }
    let [(b0, a0), (b23, a23), (ball, aall)] = rms[..] else {
        unreachable!()
    };
    assert!((b0 - 0.444).abs() < 0.005, "{b0}");
    assert!(b23 <= 0.42 && a23 <= 0.53, "{b23} {a23}");
    assert!(b23 < b0 && a23 < a0);
    assert!(aall <= 1.05 * a23 && ball <= 1.05 * b23, "{aall} {ball}");
    // Without the rule the wrist terms absorb geometry, and the guard says so.
    let e = fails(&[
        "identify",
        "--urdf",
        s(&urdf),
        "--base-link",
        "base_link",
        "--tip-link",
        "tool0",
        "--data",
        s(&b),
        "--base",
        "identify",
        "--tool",
        "0,0,109",
        "--train",
        "300",
        "--seed",
        "1",
        "--compliance",
        "all",
        "--min-torque-range",
        "0",
        "--out",
        s(&p(tmp.path(), "refused.toml")),
    ]);
    assert!(
        e.contains("implausible result: c") && e.contains("absorbs geometry"),
        "{e}"
    );
    // The URDF export keeps the geometry and says what it leaves out.
    let out = calib(&[
        "export",
        "--model",
        s(&p(tmp.path(), "ur10-23.toml")),
        "--urdf",
        s(&p(tmp.path(), "u.urdf")),
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot hold joint compliance"));
}

/// Compliance without masses is an error naming the link and where its mass was looked for.
#[test]
fn compliance_without_masses_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let e = fails(&[
        "simulate",
        "--robot",
        "panda",
        "--compliance",
        "2,3",
        "--out",
        s(&p(dir.path(), "x.csv")),
    ]);
    assert!(
        e.contains("--compliance: joint 2 needs the mass of link 2") && e.contains("panda"),
        "{e}"
    );
    let e = fails(&[
        "simulate",
        "--robot",
        "panda",
        "--compliance",
        "9",
        "--out",
        s(&p(dir.path(), "x.csv")),
    ]);
    assert!(e.contains("`9` is not a joint number (1 to 7)"), "{e}");
}

/// The rule's choice on the simulated ZU18 (its JAKA URDF masses): with true compliance on
/// joints 2 and 3, `--compliance all` keeps exactly those and recovers them; without any, it
/// keeps the same two, identified as zero within their standard errors, at no cost on the
/// held-out poses.
#[test]
fn zu18_compliance_rule_keeps_joints_2_and_3() {
    let dir = tempfile::tempdir().unwrap();
    let mut held_out = Vec::new();
    for (truth, extra) in [("c23", &["--compliance", "2,3"][..]), ("c0", &[][..])] {
        let data = p(dir.path(), &format!("{truth}.csv"));
        let mut args = vec!["simulate", "--robot", "jaka-zu18-paper", "--poses", "700"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--noise", "0.02", "--out", s(&data)]);
        ok(&args);
        let true_c: Vec<f64> = if truth == "c23" {
            let t = std::fs::read_to_string(p(dir.path(), "c23.true.toml")).unwrap();
            ["c2 = ", "c3 = "]
                .iter()
                .map(|k| {
                    let line = t.lines().find(|l| l.starts_with(k)).unwrap();
                    line[k.len()..].trim().parse().unwrap()
                })
                .collect()
        } else {
            vec![0.0, 0.0]
        };
        for comp in ["none", "all"] {
            let model = p(dir.path(), &format!("{truth}-{comp}.toml"));
            let mut args = vec![
                "identify",
                "--robot",
                "jaka-zu18-paper",
                "--data",
                s(&data),
                "--train",
                "200",
                "--out",
                s(&model),
                "--json",
            ];
            if comp == "all" {
                args.extend_from_slice(&["--compliance", "all"]);
            }
            let v = json(&args);
            let rms = v["validation"]["rms_mm"].as_f64().unwrap();
            println!(
                "ZU18 truth {truth}, --compliance {comp}: held out {rms:.5} mm, {}, dropped {}",
                v["compliance"], v["compliance_dropped"]
            );
            held_out.push(rms);
            if comp == "none" {
                continue;
            }
            let dropped: Vec<u64> = v["compliance_dropped"]
                .as_array()
                .unwrap()
                .iter()
                .map(|d| d["joint"].as_u64().unwrap())
                .collect();
            assert_eq!(dropped, [1, 4, 5, 6], "{v}");
            let c = v["compliance"].as_array().unwrap();
            assert_eq!(c.len(), 2, "{v}");
            for (c, t) in c.iter().zip(&true_c) {
                let (value, se) = (
                    c["rad_per_nm"].as_f64().unwrap(),
                    c["std_error"].as_f64().unwrap(),
                );
                assert!((value - t).abs() < 4.0 * se && se < 1e-6, "{c} against {t}");
            }
        }
    }
    let [c23_none, c23_all, c0_none, c0_all] = held_out[..] else {
        unreachable!()
    };
    // Noise 0.02 mm per axis: 0.035 mm RMS of the norm is the floor.
    assert!(c23_none > 0.15 && c23_all < 0.04, "{held_out:?}");
    assert!(c0_all <= 1.01 * c0_none, "{held_out:?}");
    // `evaluate` rebuilds the identified robot exactly (its torques from the [nominal]
    // geometry, as in identification): the same training RMS.
    let (data, model) = (p(dir.path(), "c23.csv"), p(dir.path(), "c23-full.toml"));
    let v = json(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&data),
        "--compliance",
        "2,3",
        "--out",
        s(&model),
        "--json",
    ]);
    let e = json(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&data),
        "--json",
    ]);
    let (train, again) = (
        v["train_rms_mm"].as_f64().unwrap(),
        e["rms_mm"].as_f64().unwrap(),
    );
    assert!((train - again).abs() < 1e-12, "{train} {again}");
}

/// The redundancy report covers compliance: c1 (axis 1 along gravity) and c6 (the tool point
/// on axis 6) by rule, the others kept; tilted gravity makes c1 count.
#[test]
fn redundancy_report_covers_compliance() {
    let v = json(&[
        "redundancy",
        "--robot",
        "jaka-zu18-paper",
        "--compliance",
        "all",
        "--json",
    ]);
    let reasons = &v["reasons"];
    assert!(
        reasons["c1"]
            .as_str()
            .unwrap()
            .contains("axis 1 is parallel to gravity"),
        "{v}"
    );
    assert!(
        reasons["c6"].as_str().unwrap().contains("turns joint 6"),
        "{v}"
    );
    for c in ["c2", "c3", "c4", "c5"] {
        assert!(reasons.get(c).is_none(), "{c}: {v}");
    }
    let text = ok(&[
        "redundancy",
        "--robot",
        "jaka-zu18-paper",
        "--compliance",
        "all",
    ]);
    assert!(text.contains("rules and numerical check: agree"), "{text}");
    let v = json(&[
        "redundancy",
        "--robot",
        "jaka-zu18-paper",
        "--compliance",
        "all",
        "--gravity",
        "1,0,-1",
        "--json",
    ]);
    assert!(v["reasons"].get("c1").is_none(), "{v}");
}

/// Masses, the payload and compliance survive a model file round trip, and the payload's
/// centre of mass is read in the tool frame: a tool turned by 180 deg about x with the
/// payload at z = -100 mm puts it where an unturned tool puts z = +100 mm.
#[test]
fn model_file_keeps_masses_and_payload_in_the_tool_frame() {
    let dir = tempfile::tempdir().unwrap();
    let plain = p(dir.path(), "plain.toml");
    ok(&["export", "--robot", "jaka-zu18-paper", "--mdh", s(&plain)]);
    let text = std::fs::read_to_string(&plain).unwrap();
    assert!(
        text.contains("mass = 9.68") && text.contains("com = [206.86"),
        "{text}"
    );
    let tool = "[tool]\nxyz = [0.0, 0.0, 15.0]\nrpy = [0.0, 0.0, 0.0]\n";
    assert!(text.contains(tool), "{text}");
    let variant = |name: &str, rx: f64, com_z: f64| {
        let t = text.replace(
            tool,
            &format!(
                "[tool]\nxyz = [0.0, 0.0, 100.0]\nrpy = [{rx}, 0.0, 0.0]\n\n[payload]\nmass = 10.0\ncom = [0.0, 0.0, {com_z}]\n\n[compliance]\ngravity = [0.0, 0.0, -9.80665]\n\n[compliance.rad_per_nm]\nc2 = 2e-5\nc3 = 3e-5\n"
            ),
        );
        let path = p(dir.path(), name);
        std::fs::write(&path, t).unwrap();
        path
    };
    let turned = variant("turned.toml", 180.0, -100.0);
    let same = variant("same.toml", 0.0, 100.0);
    let other = variant("other.toml", 0.0, -100.0);
    let fk = |m: &Path| {
        let v = json(&[
            "fk",
            "--model",
            s(m),
            "--q",
            "10,60,-30,80,20,0",
            "--deg",
            "--json",
        ]);
        let x: Vec<f64> = v["position_mm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        x
    };
    let gap = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (t, s_, o) = (fk(&turned), fk(&same), fk(&other));
    assert!(gap(&t, &s_) < 1e-9, "{t:?} {s_:?}");
    assert!(
        gap(&t, &o) > 1e-3,
        "the payload position must matter: {t:?} {o:?}"
    );
    // The round trip keeps every number.
    let back = p(dir.path(), "back.toml");
    ok(&["export", "--model", s(&turned), "--mdh", s(&back)]);
    let again = std::fs::read_to_string(&back).unwrap();
    for key in ["mass = 10.0", "c2 = 2e-5", "c3 = 3e-5", "mass = 9.68"] {
        assert!(again.contains(key), "{key}: {again}");
    }
    assert!(gap(&fk(&back), &t) < 1e-9);
    let com_line = again
        .lines()
        .skip_while(|l| *l != "[payload]")
        .find(|l| l.starts_with("com = "))
        .unwrap();
    let com: Vec<f64> = com_line["com = [".len()..com_line.len() - 1]
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect();
    assert!(gap(&com, &[0.0, 0.0, -100.0]) < 1e-9, "{com_line}");
}

/// `calib plan` on the real UR10 data (skipped without `../shared`): candidates are the first
/// 1000 rows of Series B; the planned `M` poses and 10 seeded random sets of `M` are
/// identified (`--base identify`, the tool point) and evaluated on the last 495 rows. The
/// planned set is no worse than the random mean at every `M`, and at 15 and 20 poses at
/// least 10 % better than the mean and 25 % better than the worst draw (a draw whose
/// identification fails counts as the worst). Geometric only, then with compliance on
/// joints 2 and 3 in the selection and the identification.
#[test]
fn ur10_planned_poses_beat_random_ones() {
    let Some(shared) = shared(&[
        "datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv",
        "urdf/ur10.urdf",
    ]) else {
        return;
    };
    let b = shared
        .join("datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv");
    let urdf = shared.join("urdf/ur10.urdf");
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(&b).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1496, "header and 1495 rows");
    let write = |name: &str, rows: &[&str]| {
        let path = p(tmp.path(), name);
        let mut t = format!("{}\n", lines[0]);
        for r in rows {
            t.push_str(r);
            t.push('\n');
        }
        std::fs::write(&path, t).unwrap();
        path
    };
    let first = write("first.csv", &lines[1..1001]);
    let last = write("last.csv", &lines[1001..]);
    let robot = [
        "--urdf",
        s(&urdf),
        "--base-link",
        "base_link",
        "--tip-link",
        "tool0",
        "--tool",
        "0,0,109",
        "--base",
        "identify",
    ];
    // Held-out RMS of the model identified on `data`, or None when identification fails.
    let held_out = |data: &Path, extra: &[&str]| -> Option<f64> {
        let model = p(tmp.path(), "m.toml");
        let mut args = vec!["identify"];
        args.extend_from_slice(&robot);
        args.extend_from_slice(&["--data", s(data), "--out", s(&model)]);
        args.extend_from_slice(extra);
        if !calib(&args).status.success() {
            return None;
        }
        let e = json(&[
            "evaluate",
            "--model",
            s(&model),
            "--data",
            s(&last),
            "--json",
        ]);
        e["rms_mm"].as_f64()
    };
    for extra in [&[][..], &["--compliance", "2,3"][..]] {
        for m in [15usize, 20, 30, 40] {
            let plan = p(tmp.path(), &format!("plan{m}.csv"));
            let ms = m.to_string();
            let mut args = vec!["plan"];
            args.extend_from_slice(&robot);
            args.extend_from_slice(&[
                "--candidates",
                s(&first),
                "--select",
                &ms,
                "--out",
                s(&plan),
                "--json",
            ]);
            args.extend_from_slice(extra);
            let v = json(&args);
            assert_eq!(v["selected"], m as u64);
            assert_eq!(v["candidates"], 1000);
            // The chosen rows, unchanged.
            let out = std::fs::read_to_string(&plan).unwrap();
            let rows: Vec<&str> = out.lines().collect();
            assert_eq!(rows.len(), m + 1);
            assert_eq!(rows[0], lines[0]);
            for (row, line) in rows[1..].iter().zip(v["rows"].as_array().unwrap()) {
                assert_eq!(*row, lines[line.as_u64().unwrap() as usize - 1]);
            }
            let planned = held_out(&plan, extra).expect("the planned set identifies");
            let mut rng = calib::rng::Rng::seed_from_u64(m as u64);
            let mut random = Vec::new();
            for draw in 0..10 {
                let mut idx: Vec<usize> = (1..1001).collect();
                for i in 0..m {
                    let j = i + rng.below((idx.len() - i) as u64) as usize;
                    idx.swap(i, j);
                }
                let rows: Vec<&str> = idx[..m].iter().map(|&k| lines[k]).collect();
                let data = write(&format!("random{m}-{draw}.csv"), &rows);
                random.push(held_out(&data, extra));
            }
            let ok: Vec<f64> = random.iter().flatten().copied().collect();
            let mean = ok.iter().sum::<f64>() / ok.len() as f64;
            let worst = if ok.len() < random.len() {
                f64::INFINITY
            } else {
                ok.iter().copied().fold(0.0, f64::max)
            };
            println!(
                "UR10 plan {extra:?} M = {m}: planned {planned:.4} mm; random mean {mean:.4} mm over {} of 10 draws, worst {worst:.4} mm; draws {random:?}",
                ok.len()
            );
            assert!(
                planned <= mean,
                "M = {m}: {planned} against the random mean {mean}"
            );
            if m <= 20 {
                assert!(planned <= 0.9 * mean, "M = {m}: {planned} against {mean}");
                assert!(
                    planned <= 0.75 * worst,
                    "M = {m}: {planned} against {worst}"
                );
            }
        }
    }
}

/// `calib plan`'s errors and its `--sample` output.
#[test]
fn plan_errors_and_sampled_candidates() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "plan.csv");
    let base = ["plan", "--robot", "jaka-zu18-paper", "--out", s(&out)];
    fn with<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        let mut a = base.to_vec();
        a.extend_from_slice(extra);
        a
    }
    let e = fails(&with(&base, &["--sample", "10", "--select", "11"]));
    assert!(
        e.contains("cannot select 11 poses from 10 candidates"),
        "{e}"
    );
    let e = fails(&with(&base, &["--sample", "100", "--select", "5"]));
    assert!(
        e.contains("5 poses give 15 position rows, fewer than the 22 identifiable parameters; select at least 8"),
        "{e}"
    );
    let e = fails(&with(&base, &["--select", "5"]));
    assert!(e.contains("--candidates FILE.csv or --sample K"), "{e}");
    assert!(!out.exists(), "nothing written on errors");
    // Candidates outside the limits: the file, line, column and joint.
    let cands = p(dir.path(), "cands.csv");
    std::fs::write(&cands, "q1,q2,q3,q4,q5,q6\n0,1,0.5,1,0,0\n0,1,4,1,0,0\n").unwrap();
    let e = fails(&with(&base, &["--candidates", s(&cands), "--select", "1"]));
    assert!(
        e.contains("cands.csv: line 3, column 3 (`q3`): joint 3 at 4 rad, outside its limits"),
        "{e}"
    );
    // Sampled: deterministic, q1..q6 in rad, a figure beside it, the JSON keys.
    let v = json(&with(
        &base,
        &[
            "--sample",
            "300",
            "--select",
            "25",
            "--target-mm",
            "0.015",
            "--json",
        ],
    ));
    let first = std::fs::read_to_string(&out).unwrap();
    assert!(first.starts_with("q1,q2,q3,q4,q5,q6\n"), "{first}");
    assert_eq!(first.lines().count(), 26);
    let svg = std::fs::read_to_string(p(dir.path(), "plan.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("predicted RMS error"),
        "svg"
    );
    for key in ["indices", "random"] {
        for k in ["o1", "o3", "o4", "condition_number"] {
            assert!(v[key][k].as_f64().unwrap() > 0.0, "{key}.{k}: {v}");
        }
    }
    assert!(
        v["indices"]["o1"].as_f64() > v["random"]["o1"].as_f64(),
        "{v}"
    );
    let rms = v["predicted_rms_mm"].as_f64().unwrap();
    assert!((0.001..0.05).contains(&rms), "{v}");
    let rec = v["recommended_poses"].as_u64().unwrap();
    assert!((8..=300).contains(&rec), "{v}");
    assert_eq!(v["identifiable"], 22);
    json(&with(
        &base,
        &["--sample", "300", "--select", "25", "--json"],
    ));
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        first,
        "deterministic"
    );
}

/// `identify --fix` keeps parameters at nominal, `--only` estimates just the named ones (within
/// `--params`), and a wrong name is an error that lists the model's names.
#[test]
fn identify_fix_and_only_masks() {
    let dir = tempfile::tempdir().unwrap();
    let data = p(dir.path(), "m.csv");
    ok(&[
        "simulate",
        "--robot",
        "jaka-zu18-paper",
        "--poses",
        "60",
        "--out",
        s(&data),
    ]);
    let id = |extra: &[&str]| {
        let out = p(dir.path(), "fit.toml");
        let mut a = vec![
            "identify",
            "--robot",
            "jaka-zu18-paper",
            "--data",
            s(&data),
            "--out",
            s(&out),
            "--json",
        ];
        a.extend_from_slice(extra);
        (json(&a), std::fs::read_to_string(&out).unwrap())
    };
    let (v, model) = id(&["--fix", "x_t,y_t,a2"]);
    assert_eq!(v["estimated"], 29, "{v}");
    // The fixed ones are written at their nominal values.
    assert!(model.contains("xyz = [0.0, 0.0, "), "{model}");
    let (all, _) = id(&[]);
    assert!(
        all["train_rms_mm"].as_f64() < v["train_rms_mm"].as_f64(),
        "{all} {v}"
    );
    let (v, _) = id(&["--method", "ls", "--only", "a2,d2,theta2,alpha1"]);
    assert_eq!(v["estimated"], 4, "{v}");
    let (v, _) = id(&[
        "--method",
        "ls",
        "--only",
        "a2,d2,theta2,alpha1",
        "--fix",
        "d2",
    ]);
    assert_eq!(v["estimated"], 3, "{v}");
    let x = p(dir.path(), "x.toml");
    let mut a = vec![
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&data),
        "--out",
        s(&x),
    ];
    let e = fails(&[&a[..], &["--fix", "x_t,foo"]].concat());
    assert!(
        e.contains("--fix: names[1] = `foo` is not a parameter name")
            && e.contains("this model has a0-a5, d1-d6"),
        "{e}"
    );
    let e = fails(&[&a[..], &["--fix", "base_x"]].concat());
    assert!(e.contains("--fix") && e.contains("base_x"), "{e}");
    a.extend_from_slice(&["--method", "ls"]);
    let e = fails(&[&a[..], &["--only", "d3"]].concat());
    assert!(
        e.contains("--only: d3 is not in the set --params reduced gives"),
        "{e}"
    );
    let e = fails(&[&a[..], &["--only", "d2", "--fix", "d2"]].concat());
    assert!(e.contains("no parameter is left to estimate"), "{e}");
}

/// A pose far off the fit (a gross measurement error) gets a warning naming its CSV line, and
/// the JSON lists it under `outliers` beyond 5 robust sigmas; clean data gets none there.
#[test]
fn gross_errors_are_named_by_line() {
    let dir = tempfile::tempdir().unwrap();
    let data = p(dir.path(), "m.csv");
    ok(&[
        "simulate",
        "--robot",
        "jaka-zu18-paper",
        "--poses",
        "80",
        "--noise",
        "0.02",
        "--out",
        s(&data),
    ]);
    let model = p(dir.path(), "fit.toml");
    let run = |file: &Path| {
        let out = calib(&[
            "identify",
            "--robot",
            "jaka-zu18-paper",
            "--data",
            s(file),
            "--out",
            s(&model),
            "--json",
        ]);
        assert!(out.status.success());
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        (v, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    // Poses beyond `sigmas` robust sigmas in the JSON's outliers (those beyond 3).
    let beyond = |v: &Value, sigmas: f64| -> Vec<u64> {
        v["outliers"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|o| o["robust_sigmas"].as_f64().unwrap() > sigmas)
            .map(|o| o["line"].as_u64().unwrap())
            .collect()
    };
    let (v, err) = run(&data);
    assert!(!err.contains("robust sigmas"), "{err}");
    assert_eq!(beyond(&v, 5.0), Vec::<u64>::new(), "{v}");
    assert!(beyond(&v, 3.0).len() <= 8, "{v}");
    assert_eq!(v["loss"], "none");
    // Lines 11 and 40 (rows 10 and 39) moved by 3 mm along x.
    let text = std::fs::read_to_string(&data).unwrap();
    let bad: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 10 || i == 39 {
                let mut c: Vec<String> = l.split(',').map(str::to_owned).collect();
                let x: f64 = c[6].parse().unwrap();
                c[6] = format!("{:?}", x + 3.0);
                c.join(",")
            } else {
                l.to_owned()
            }
        })
        .collect();
    let corrupt = p(dir.path(), "bad.csv");
    std::fs::write(&corrupt, bad.join("\n") + "\n").unwrap();
    let (v, err) = run(&corrupt);
    for line in [11, 40] {
        assert!(
            err.contains(&format!("bad.csv: line {line}: residual")),
            "{line}: {err}"
        );
    }
    let lines = beyond(&v, 5.0);
    assert_eq!(lines.len(), 2, "{v}");
    assert!(lines.contains(&11) && lines.contains(&40), "{v}");
}

/// Gross errors on real data (skipped without `../shared`): 300 seeded training poses of the
/// UR10's Series B, 3 % of them moved by 5-50 mm in random directions. With `--robust huber`
/// (and `cauchy`) the held-out RMS on the 1195 clean others stays within 3 % of the clean fit's,
/// and the corrupted lines are listed as outliers with small weights; without a loss the error
/// grows.
#[test]
fn ur10_gross_errors_with_a_robust_loss() {
    let Some(shared) = shared(&[
        "datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv",
        "urdf/ur10.urdf",
    ]) else {
        return;
    };
    let b = shared
        .join("datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv");
    let urdf = shared.join("urdf/ur10.urdf");
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(&b).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<&str> = lines[0].split(';').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let xyz = [
        col("measurement_x"),
        col("measurement_y"),
        col("measurement_z"),
    ];
    let mut rng = calib::rng::Rng::seed_from_u64(28);
    let mut idx: Vec<usize> = (1..lines.len()).collect();
    for i in 0..300 {
        let j = i + rng.below((idx.len() - i) as u64) as usize;
        idx.swap(i, j);
    }
    let write = |name: &str, rows: &[String]| {
        let path = p(tmp.path(), name);
        std::fs::write(&path, format!("{}\n{}\n", lines[0], rows.join("\n"))).unwrap();
        path
    };
    let clean: Vec<String> = idx[..300].iter().map(|&k| lines[k].to_owned()).collect();
    let rest: Vec<String> = idx[300..].iter().map(|&k| lines[k].to_owned()).collect();
    let rest = write("rest.csv", &rest);
    // 9 of the 300 training rows (3 %), offsets of 5-50 mm in random directions.
    let mut corrupt = clean.clone();
    let mut bad_lines = Vec::new();
    for k in 0..9 {
        let row = rng.below(300) as usize;
        if bad_lines.contains(&(row + 2)) {
            continue;
        }
        bad_lines.push(row + 2);
        let dir = loop {
            let v = [0, 1, 2].map(|_| rng.uniform(-1.0, 1.0));
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n > 0.1 && n <= 1.0 {
                break v.map(|c| c / n);
            }
        };
        let size = 5.0 + 45.0 * k as f64 / 8.0;
        let mut cells: Vec<String> = corrupt[row].split(';').map(str::to_owned).collect();
        for (a, &c) in xyz.iter().enumerate() {
            let v: f64 = cells[c].replace(',', ".").parse().unwrap();
            cells[c] = format!("{}", v + size * dir[a]).replace('.', ",");
        }
        corrupt[row] = cells.join(";");
    }
    assert!(bad_lines.len() >= 8, "{bad_lines:?}");
    let clean = write("clean.csv", &clean);
    let corrupt = write("corrupt.csv", &corrupt);
    let fit = |data: &Path, robust: &str| -> (f64, Value) {
        let model = p(tmp.path(), "m.toml");
        let v = json(&[
            "identify",
            "--urdf",
            s(&urdf),
            "--base-link",
            "base_link",
            "--tip-link",
            "tool0",
            "--tool",
            "0,0,109",
            "--base",
            "identify",
            "--data",
            s(data),
            "--robust",
            robust,
            "--out",
            s(&model),
            "--json",
        ]);
        assert_eq!(v["loss"], robust);
        let e = json(&[
            "evaluate",
            "--model",
            s(&model),
            "--data",
            s(&rest),
            "--json",
        ]);
        (e["rms_mm"].as_f64().unwrap(), v)
    };
    let (reference, _) = fit(&clean, "none");
    let (plain, v) = fit(&corrupt, "none");
    println!(
        "UR10 gross errors: held out {reference:.4} mm clean, {plain:.4} mm corrupted without a loss ({:+.1} %); corrupted lines {bad_lines:?}",
        100.0 * (plain / reference - 1.0)
    );
    assert!(plain > 1.1 * reference, "{plain} vs {reference}");
    // Without a loss they are named, not down-weighted.
    for o in v["outliers"].as_array().unwrap() {
        assert_eq!(o["weight"], 1.0);
    }
    for robust in ["huber", "cauchy"] {
        let (clean_robust, _) = fit(&clean, robust);
        let (held_out, v) = fit(&corrupt, robust);
        let listed: Vec<u64> = v["outliers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| o["line"].as_u64().unwrap())
            .collect();
        let found = bad_lines
            .iter()
            .filter(|&&l| listed.contains(&(l as u64)))
            .count();
        let worst_weight = v["outliers"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|o| bad_lines.contains(&(o["line"].as_u64().unwrap() as usize)))
            .map(|o| o["weight"].as_f64().unwrap())
            .fold(0.0, f64::max);
        println!(
            "UR10 gross errors, --robust {robust}: held out {held_out:.4} mm ({:+.2} % of the clean fit), clean data {clean_robust:.4} mm; {found} of {} corrupted lines listed among {} outliers, largest weight {worst_weight:.4}, robust sigma {:.4} mm",
            100.0 * (held_out / reference - 1.0),
            bad_lines.len(),
            listed.len(),
            v["robust_sigma_mm"]
        );
        assert!(
            held_out <= 1.03 * reference,
            "{robust}: {held_out} vs {reference}"
        );
        assert!(
            found * 10 >= bad_lines.len() * 9,
            "{robust}: {found} of {bad_lines:?} in {listed:?}"
        );
        assert!(worst_weight < 0.2, "{robust}: {worst_weight}");
    }
}

/// `simulate --outliers` corrupts whole rows (the others exactly as without it) and lists
/// their lines; `identify --robust` down-weights exactly those, and its model fits the clean
/// rows at the noise level where least squares does not.
#[test]
fn simulated_gross_errors_and_robust_identification() {
    let dir = tempfile::tempdir().unwrap();
    let (bad, clean) = (p(dir.path(), "bad.csv"), p(dir.path(), "clean.csv"));
    let sim = |out: &Path, extra: &[&str]| {
        let mut a = vec![
            "simulate",
            "--robot",
            "jaka-zu18-paper",
            "--poses",
            "120",
            "--noise",
            "0.02",
            "--out",
            s(out),
            "--json",
        ];
        a.extend_from_slice(extra);
        json(&a)
    };
    let v = sim(&bad, &["--outliers", "0.05", "--outlier-mm", "20"]);
    sim(&clean, &[]);
    let gross: Vec<u64> = v["outliers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["line"].as_u64().unwrap())
        .collect();
    assert_eq!(gross.len(), 6, "{v}");
    let (a, b) = (
        std::fs::read_to_string(&bad).unwrap(),
        std::fs::read_to_string(&clean).unwrap(),
    );
    for (i, (x, y)) in a.lines().zip(b.lines()).enumerate() {
        assert_eq!(x != y, gross.contains(&(i as u64 + 1)), "line {}", i + 1);
    }
    let model = p(dir.path(), "fit.toml");
    let fit = |robust: &str| -> (Value, f64) {
        let v = json(&[
            "identify",
            "--robot",
            "jaka-zu18-paper",
            "--data",
            s(&bad),
            "--robust",
            robust,
            "--out",
            s(&model),
            "--json",
        ]);
        let e = json(&[
            "evaluate",
            "--model",
            s(&model),
            "--data",
            s(&clean),
            "--json",
        ]);
        (v, e["rms_mm"].as_f64().unwrap())
    };
    let (_, plain) = fit("none");
    for robust in ["huber", "cauchy"] {
        let (v, rms) = fit(robust);
        let listed: Vec<(u64, f64)> = v["outliers"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|o| o["robust_sigmas"].as_f64().unwrap() > 5.0)
            .map(|o| (o["line"].as_u64().unwrap(), o["weight"].as_f64().unwrap()))
            .collect();
        println!("simulated gross errors, --robust {robust}: clean rows {rms:.4} mm (least squares {plain:.4} mm), listed {listed:?}");
        let mut lines: Vec<u64> = listed.iter().map(|l| l.0).collect();
        lines.sort_unstable();
        assert_eq!(lines, gross, "{v}");
        assert!(listed.iter().all(|l| l.1 < 0.2), "{listed:?}");
        // The noise is 0.02 mm per axis (0.035 mm as a 3-D RMS).
        assert!(rms < 0.05, "{robust}: {rms}");
        assert!(plain > 4.0 * rms, "{plain} vs {rms}");
    }
    let e = fails(&[
        "identify",
        "--robot",
        "jaka-zu18-paper",
        "--data",
        s(&bad),
        "--outlier-sigma",
        "0",
        "--out",
        s(&model),
    ]);
    assert!(e.contains("--outlier-sigma"), "{e}");
    for (opt, v) in [("--outliers", "0.7"), ("--outlier-mm", "0")] {
        let e = fails(&[
            "simulate",
            "--robot",
            "jaka-zu18-paper",
            "--out",
            s(&bad),
            opt,
            v,
        ]);
        assert!(e.contains(opt), "{e}");
    }
}

/// `--position-std` weights each pose by its measurement variance: with half the poses 25
/// times noisier (and saying so), the weighted fit is closer to the truth; a standard deviation
/// that is not positive is an error at its cell.
#[test]
fn position_std_weights_the_poses() {
    let dir = tempfile::tempdir().unwrap();
    let (noisy, clean) = (p(dir.path(), "noisy.csv"), p(dir.path(), "clean.csv"));
    for (out, noise) in [(&noisy, "0.02"), (&clean, "0")] {
        ok(&[
            "simulate",
            "--robot",
            "jaka-zu18-paper",
            "--poses",
            "120",
            "--noise",
            noise,
            "--out",
            s(out),
        ]);
    }
    // Every second row gets 0.5 mm more noise per axis, and a `std` column says which.
    let mut rng = calib::rng::Rng::seed_from_u64(7);
    let text = std::fs::read_to_string(&noisy).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        if i == 0 {
            out.push_str(&format!("{line},std,sx,sy,sz\n"));
            continue;
        }
        let mut c: Vec<String> = line.split(',').map(str::to_owned).collect();
        let std = if i % 2 == 0 { 0.5 } else { 0.02 };
        if i % 2 == 0 {
            for cell in &mut c[6..9] {
                let v: f64 = cell.parse().unwrap();
                *cell = format!("{:?}", v + 0.5 * rng.normal());
            }
        }
        out.push_str(&format!("{},{std},{std},{std},{std}\n", c.join(",")));
    }
    let mixed = p(dir.path(), "mixed.csv");
    std::fs::write(&mixed, &out).unwrap();
    let model = p(dir.path(), "fit.toml");
    let truth_error = |extra: &[&str]| -> f64 {
        let mut a = vec![
            "identify",
            "--robot",
            "jaka-zu18-paper",
            "--data",
            s(&mixed),
            "--out",
            s(&model),
        ];
        a.extend_from_slice(extra);
        ok(&a);
        json(&[
            "evaluate",
            "--model",
            s(&model),
            "--data",
            s(&clean),
            "--json",
        ])["rms_mm"]
            .as_f64()
            .unwrap()
    };
    let plain = truth_error(&[]);
    let weighted = truth_error(&["--position-std", "std"]);
    let three = truth_error(&["--position-std", "sx,sy,sz"]);
    println!("--position-std: error against the truth {weighted:.4} mm weighted, {plain:.4} mm unweighted");
    assert!(weighted < 0.5 * plain, "{weighted} vs {plain}");
    assert!((three - weighted).abs() < 1e-9, "{three} vs {weighted}");
    // Bad standard deviations and columns.
    for (bad, cell) in [("0", "0"), ("-0.1", "-0.1")] {
        let t = out.replacen(
            ",0.02,0.02,0.02,0.02\n",
            &format!(",{bad},0.02,0.02,0.02\n"),
            1,
        );
        std::fs::write(&mixed, &t).unwrap();
        let e = fails(&[
            "identify",
            "--robot",
            "jaka-zu18-paper",
            "--data",
            s(&mixed),
            "--position-std",
            "std",
            "--out",
            s(&model),
        ]);
        assert!(
            e.contains("line 2, column 10 (`std`): a standard deviation must be above 0 mm")
                && e.contains(&format!("got {cell}")),
            "{e}"
        );
    }
    for cols in ["sx,sy", "nope"] {
        let e = fails(&[
            "identify",
            "--robot",
            "jaka-zu18-paper",
            "--data",
            s(&mixed),
            "--position-std",
            cols,
            "--out",
            s(&model),
        ]);
        assert!(e.contains("--position-std"), "{e}");
    }
}

/// `calib ik` inverts `calib fk` (position and pose targets, rad and deg, several robots), and
/// its errors name the option.
#[test]
fn ik_inverts_fk() {
    for (robot, q, start) in [
        (
            "ur10",
            "0.3,-1.2,1.4,-0.5,1.1,0.2",
            "0.5,-1.0,1.2,-0.3,1.3,0.0",
        ),
        (
            "jaka-zu18-paper",
            "0.4,1.2,-0.9,0.6,1.0,-0.3",
            "0.2,1.4,-0.7,0.4,1.2,-0.1",
        ),
        (
            "panda",
            "0.2,-0.4,0.1,-2.0,0.3,1.8,0.5",
            "0.3,-0.3,0.0,-1.8,0.2,1.6,0.6",
        ),
    ] {
        let f = json(&["fk", "--robot", robot, "--q", q, "--json"]);
        let p: Vec<f64> = f["position_mm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let rpy: Vec<f64> = f["rpy_deg"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let pose: Vec<String> = p.iter().chain(&rpy).map(|v| format!("{v:?}")).collect();
        for target in [pose[..3].join(","), pose.join(",")] {
            let v = json(&[
                "ik", "--robot", robot, "--target", &target, "--start", start, "--json",
            ]);
            assert_eq!(v["converged"], true, "{robot}: {v}");
            assert!(v["residual_mm"].as_f64().unwrap() < 1e-9, "{v}");
            let got: Vec<String> = v["q"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| format!("{:?}", x.as_f64().unwrap()))
                .collect();
            let back = json(&["fk", "--robot", robot, "--q", &got.join(","), "--json"]);
            close(&back["position_mm"], &p, 1e-9);
            if target == pose.join(",") {
                // A 6-joint arm's pose answer near the start is the configuration itself.
                close(&back["rpy_deg"], &rpy, 1e-9);
                if robot != "panda" {
                    let want: Vec<f64> = q.split(',').map(|x| x.parse().unwrap()).collect();
                    close(&v["q"], &want, 1e-9);
                }
            }
        }
    }
    // Degrees in and out.
    let v = json(&[
        "ik",
        "--robot",
        "ur10",
        "--target",
        "300,-200,600",
        "--start",
        "20,-60,70,-30,60,10",
        "--deg",
        "--json",
    ]);
    let rad: Vec<f64> = v["q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap().to_degrees())
        .collect();
    close(&v["q_deg"], &rad, 1e-9);
    for (args, want) in [
        (
            &["--target", "300,-200", "--start", "0,-1,1,0,1,0"][..],
            "--target: expected 3 values",
        ),
        (
            &["--target", "300,-200,600", "--start", "0,-1,1"][..],
            "--start: 3 values given, the robot has 6 joints",
        ),
        (
            &[
                "--target",
                "3000,-200,600",
                "--start",
                "0.3,-1.0,1.2,-0.5,1.0,0.2",
            ][..],
            "ik: not reached from --start after 100 steps",
        ),
        (
            &["--target", "300,-200,600", "--start", "0,-1,1,0,1,9"][..],
            "ik: joint 6: the start configuration has 9",
        ),
    ] {
        let mut a = vec!["ik", "--robot", "ur10"];
        a.extend_from_slice(args);
        let e = fails(&a);
        assert!(e.contains(want), "{e}");
    }
}

/// `text` with the values of every `xyz="..."` / `rpy="..."` attribute of its `<origin>` tags
/// emptied, and the elements `export --patch` adds (from its first `<!-- calib:` comment to
/// the end of the robot) cut: what must be byte for byte the vendor's.
fn without_origin_values(text: &str) -> String {
    let text = match text.find("  <!-- calib:") {
        Some(k) => {
            let end = text.rfind("</robot>").expect("</robot>");
            format!("{}{}", &text[..k], &text[end..])
        }
        None => text.to_owned(),
    };
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(k) = rest.find("<origin") {
        out.push_str(&rest[..k]);
        let tag_end = k + rest[k..].find('>').expect("origin tag closed") + 1;
        let mut tag = &rest[k..tag_end];
        while let Some(a) = ["xyz=\"", "rpy=\""]
            .iter()
            .filter_map(|n| tag.find(n).map(|p| p + n.len()))
            .min()
        {
            out.push_str(&tag[..a]);
            let close = a + tag[a..].find('"').expect("quoted");
            tag = &tag[close..];
        }
        out.push_str(tag);
        rest = &rest[tag_end..];
    }
    out.push_str(rest);
    out
}

/// The vendor URDFs, each with the tip link its chain ends at (`None`: the default tip).
const VENDOR_URDFS: &[(&str, Option<&str>)] = &[
    ("jaka_zu3.urdf", None),
    ("jaka_zu5.urdf", None),
    ("jaka_zu7.urdf", None),
    ("jaka_zu12.urdf", None),
    ("jaka_zu18.urdf", None),
    ("jaka_zu20.urdf", None),
    ("jaka_zu30.urdf", None),
    ("ur5e.urdf", Some("tool0")),
    ("ur10.urdf", Some("tool0")),
    ("franka_panda.urdf", Some("panda_hand")),
    ("kuka_iiwa14.urdf", Some("iiwa_link_ee")),
    ("kinova_jaco2_j2n6s300.urdf", Some("j2n6s300_end_effector")),
    ("kinova_gen3_7dof.urdf", None),
];

/// `export --patch` on every vendor URDF, with a model of it with preset errors (the true
/// model `simulate` writes): the file read back has the model's tool poses to 1e-9 mm and
/// 1e-9 rad over 1000 configurations, every joint and link name, mesh and comment is kept, and
/// outside the origins of the chain's joints and the added elements it is the vendor's file
/// byte for byte.
#[test]
fn export_patch_writes_the_calibration_into_every_vendor_urdf() {
    let names: Vec<String> = VENDOR_URDFS
        .iter()
        .map(|(f, _)| format!("urdf/{f}"))
        .collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let Some(root) = shared(&refs) else { return };
    let dir = tempfile::tempdir().expect("tempdir");
    for (file, tip) in VENDOR_URDFS {
        let vendor = root.join("urdf").join(file);
        let text = std::fs::read_to_string(&vendor).expect("vendor file");
        // `simulate` samples inside the limits: the Gen3's unlimited joints get +-pi in a copy.
        let source = if text.contains("type=\"continuous\"") && file.starts_with("kinova_gen3") {
            let copy = p(dir.path(), "limited.urdf");
            let limited = text
                .replace("type=\"continuous\"", "type=\"revolute\"")
                .replace(
                    "<limit effort=",
                    "<limit lower=\"-3.14\" upper=\"3.14\" effort=",
                );
            std::fs::write(&copy, limited).expect("write");
            copy
        } else {
            vendor.clone()
        };
        let stem = file.trim_end_matches(".urdf");
        let csv = p(dir.path(), &format!("{stem}.csv"));
        let mut args = vec!["simulate", "--urdf", s(&source), "--poses", "3"];
        if let Some(t) = tip {
            args.extend(["--tip-link", t]);
        }
        args.extend(["--out", s(&csv)]);
        ok(&args);
        let truth = p(dir.path(), &format!("{stem}.true.toml"));
        let out = p(dir.path(), &format!("patched-{file}"));
        let v = json(&[
            "export",
            "--model",
            s(&truth),
            "--urdf",
            s(&out),
            "--patch",
            s(&vendor),
            "--json",
        ]);
        let patch = &v["patch"];
        let check = (
            patch["check_mm"].as_f64().unwrap(),
            patch["check_rad"].as_f64().unwrap(),
        );
        assert!(check.0 <= 1e-9 && check.1 <= 1e-9, "{file}: {check:?}");
        let written = std::fs::read_to_string(&out).expect("patched file");
        assert_eq!(
            without_origin_values(&written),
            without_origin_values(&text),
            "{file}: the patched file differs from the vendor's outside the origins"
        );
        // The chain's origins changed (the model has errors), and a tool point was added.
        let chain = calib::urdf::UrdfChain::from_file(
            &vendor,
            &calib::urdf::UrdfOptions {
                tip_link: tip.map(str::to_owned),
                ..Default::default()
            },
        )
        .expect("vendor chain");
        let changed: Vec<&str> = patch["changed"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap())
            .collect();
        assert_eq!(changed, chain.joint_names, "{file}");
        let added = patch["added"].to_string();
        assert!(added.contains("calibrated_tool"), "{file}: {added}");
        // Every name and mesh of the vendor's file is still there.
        for needle in [
            "<link name=",
            "<joint name=",
            "<mesh ",
            "<!--",
            "<transmission",
        ] {
            assert_eq!(
                written.matches(needle).count(),
                text.matches(needle).count()
                    + match needle {
                        "<link name=" | "<joint name=" => added.matches("calibrated_").count(),
                        "<!--" => added.matches("calibrated_").count(),
                        _ => 0,
                    },
                "{file}: count of {needle}"
            );
        }
        // The patched file reads back to the calibrated chain with the vendor's names.
        let back = calib::urdf::UrdfChain::from_file(
            &out,
            &calib::urdf::UrdfOptions {
                tip_link: Some("calibrated_tool".into()),
                parallel_tolerance: 0.05,
                ..Default::default()
            },
        )
        .expect("patched chain");
        assert_eq!(back.joint_names, chain.joint_names, "{file}");
    }
}

/// `export --patch` with an identified model (its nominal model and an identified base), with
/// a predefined robot, and the errors: another robot's file, a model far from the file's
/// robot, a file patched already.
#[test]
fn export_patch_models_and_mismatches() {
    let Some(root) = shared(&[
        "urdf/jaka_zu18.urdf",
        "urdf/jaka_zu7.urdf",
        "urdf/ur10.urdf",
    ]) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let zu18 = root.join("urdf/jaka_zu18.urdf");
    let csv = p(dir.path(), "zu18.csv");
    ok(&[
        "simulate",
        "--urdf",
        s(&zu18),
        "--poses",
        "60",
        "--noise",
        "0.01",
        "--out",
        s(&csv),
    ]);
    let model = p(dir.path(), "zu18.toml");
    ok(&[
        "identify",
        "--urdf",
        s(&zu18),
        "--data",
        s(&csv),
        "--base",
        "identify",
        "--out",
        s(&model),
    ]);
    let out = p(dir.path(), "patched.urdf");
    let export = |model: &Path, vendor: &Path| -> Vec<String> {
        vec![
            "export".into(),
            "--model".into(),
            s(model).into(),
            "--urdf".into(),
            s(&out).into(),
            "--patch".into(),
            s(vendor).into(),
            "--json".into(),
        ]
    };
    let args = export(&model, &zu18);
    let v = json(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(v["patch"]["check_mm"].as_f64().unwrap() <= 1e-9, "{v}");
    assert_eq!(
        v["patch"]["added"].to_string(),
        r#"["calibrated_base","calibrated_tool"]"#
    );
    let back = calib::urdf::UrdfChain::from_file(&out, &calib::urdf::UrdfOptions::default())
        .expect("patched file");
    assert_eq!(back.base_link, "calibrated_base");

    // A predefined robot (exact 90 deg): the origins the file writes with `1.5708` change.
    let v = json(&[
        "export",
        "--robot",
        "jaka-zu18",
        "--urdf",
        s(&out),
        "--patch",
        s(&zu18),
        "--json",
    ]);
    assert_eq!(
        v["patch"]["changed"].to_string(),
        r#"["joint_2","joint_5","joint_6"]"#
    );
    assert!(v["patch"]["check_mm"].as_f64().unwrap() <= 1e-9, "{v}");
    ok(&args.iter().map(String::as_str).collect::<Vec<_>>());

    // Patching the file written: refused.
    let e = fails(
        &args.iter().map(String::as_str).collect::<Vec<_>>()[..6]
            .iter()
            .copied()
            .chain([s(&out)])
            .collect::<Vec<_>>(),
    );
    assert!(e.contains("already has a `calibrated_tool`"), "{e}");

    // Another robot's file: the joint names differ.
    let ur10 = root.join("urdf/ur10.urdf");
    let mut a = export(&model, &ur10);
    a.extend(["--tip-link".into(), "tool0".into()]);
    let e = fails(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        e.contains("joint 1 is `shoulder_pan_joint`") && e.contains("`joint_1` in the model"),
        "{e}"
    );
    // A model without its nominal model, far from the file's robot (a Zu 18 on a Zu 7 file).
    let truth = p(dir.path(), "zu18.true.toml");
    let zu7 = root.join("urdf/jaka_zu7.urdf");
    let a = export(&truth, &zu7);
    let e = fails(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(e.contains("not a calibration of this robot"), "{e}");
    // --patch needs --urdf.
    let out = calib(&["export", "--model", s(&model), "--patch", s(&zu18)]);
    assert!(!out.status.success());
}

/// The chromium binary of the browser test: `$CALIB_CHROMIUM`, else `chromium` on the `PATH`.
/// `None` (the test is skipped) when there is none, unless `CALIB_REQUIRE_BROWSER` is set (as
/// CI sets it, after installing Debian's chromium): then the test fails.
fn chromium() -> Option<PathBuf> {
    let candidate = std::env::var_os("CALIB_CHROMIUM")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("PATH").and_then(|paths| {
                std::env::split_paths(&paths)
                    .map(|d| d.join("chromium"))
                    .find(|p| p.is_file())
            })
        });
    if candidate.is_none() {
        assert!(
            std::env::var_os("CALIB_REQUIRE_BROWSER").is_none(),
            "chromium not found, and CALIB_REQUIRE_BROWSER asks for the browser test"
        );
        println!("skipped: chromium not found");
    }
    candidate
}

/// A headless chromium screenshot of `page` in a `size` window: RGB pixels, and chromium's
/// log (console messages included).
fn screenshot(browser: &Path, page: &Path, size: (u32, u32), dir: &Path) -> (Vec<[u8; 3]>, String) {
    let png = dir.join("shot.png");
    let _ = std::fs::remove_file(&png);
    let profile = tempfile::tempdir_in(dir).expect("profile dir");
    let out = Command::new("timeout")
        .arg("120")
        .arg(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--window-size={},{}", size.0, size.1))
        .arg(format!("--screenshot={}", png.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("run chromium");
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "chromium failed: {log}");
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png).expect("screenshot written"),
    ));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    let step = info.color_type.samples();
    assert!(step >= 3, "{:?}", info.color_type);
    let pixels = buf[..info.buffer_size()]
        .chunks(step)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (pixels, log)
}

/// Pixels within a few units of `rgb`.
fn colour_count(pixels: &[[u8; 3]], rgb: [u8; 3]) -> usize {
    pixels
        .iter()
        .filter(|p| p.iter().zip(rgb).all(|(a, b)| a.abs_diff(b) <= 6))
        .count()
}

/// The report of `identify` and `evaluate`: one self-contained page (no script, no external
/// resource) that a real browser (headless chromium) renders without a console message, with
/// every figure drawn (the before and after colours in each).
#[test]
fn report_renders_in_a_headless_browser() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = p(dir.path(), "zu18.csv");
    ok(&[
        "simulate",
        "--robot",
        "jaka-zu18",
        "--poses",
        "80",
        "--noise",
        "0.02",
        "--out",
        s(&csv),
    ]);
    let model = p(dir.path(), "m.toml");
    let id_dir = p(dir.path(), "identify-report");
    let v = json(&[
        "identify",
        "--robot",
        "jaka-zu18",
        "--data",
        s(&csv),
        "--train",
        "50",
        "--out",
        s(&model),
        "--report",
        s(&id_dir),
        "--json",
    ]);
    let id_page = PathBuf::from(v["report"].as_str().expect("report path"));
    assert_eq!(id_page, id_dir.join("report.html"));
    let ev_dir = p(dir.path(), "evaluate-report");
    let v = json(&[
        "evaluate",
        "--model",
        s(&model),
        "--data",
        s(&csv),
        "--report",
        s(&ev_dir),
        "--json",
    ]);
    let ev_page = PathBuf::from(v["report"].as_str().expect("report path"));
    for (page, figures) in [(&id_page, 5), (&ev_page, 5)] {
        let html = std::fs::read_to_string(page).expect("report written");
        assert_eq!(html.matches("<svg").count(), figures, "{}", page.display());
        for banned in ["<script", " src=", " href=", "url(", "@import"] {
            assert!(!html.contains(banned), "{}: {banned}", page.display());
        }
        for section in [
            "Summary",
            "Accuracy",
            "Parameters",
            "Worst poses",
            "Warnings",
        ] {
            assert!(html.contains(&format!("<h2>{section}")), "{section}");
        }
        assert!(html.contains("Cross-validation curve") && html.contains("Convergence"));
        assert!(html.contains(">redundant<") && html.contains(">estimated<"));
    }
    let Some(browser) = chromium() else { return };
    for page in [&id_page, &ev_page] {
        let (pixels, log) = screenshot(&browser, page, (1100, 6000), dir.path());
        for bad in ["CONSOLE", "Uncaught", "net::ERR"] {
            assert!(
                !log.contains(bad),
                "{}: {bad} in chromium's log: {log}",
                page.display()
            );
        }
        let white = colour_count(&pixels, [255, 255, 255]);
        assert!(white < pixels.len(), "blank page");
        let before = colour_count(&pixels, [214, 39, 40]);
        let after = colour_count(&pixels, [31, 119, 180]);
        assert!(before > 500 && after > 500, "{before} / {after}");
        // Each figure on its own: its series are drawn.
        let html = std::fs::read_to_string(page).unwrap();
        for (k, svg) in html.split("<svg").skip(1).enumerate() {
            let svg = format!("<svg{}", &svg[..svg.find("</svg>").unwrap() + 6]);
            let file = dir.path().join(format!("figure{k}.svg"));
            std::fs::write(&file, svg).unwrap();
            let (pixels, _) = screenshot(&browser, &file, (1000, 800), dir.path());
            // Coloured pixels (not white, grey or black): the series, bars blended or not.
            let blue = pixels
                .iter()
                .filter(|p| p[2] > p[0].saturating_add(60))
                .count();
            let red = pixels
                .iter()
                .filter(|p| p[0] > p[2].saturating_add(60))
                .count();
            assert!(blue > 100, "{}: figure {k}: {blue} pixels", page.display());
            // The first three figures show the nominal model too; CV and convergence do not.
            assert_eq!(red > 100, k < 3, "{}: figure {k}: {red}", page.display());
        }
    }
}

/// `simulate --json`'s `identify_args` (the `--position`, `--tool` and orientation options
/// that read its file), as owned strings.
fn simulated_identify_args(sim: &Value) -> Vec<String> {
    sim["identify_args"]
        .as_array()
        .expect("identify_args")
        .iter()
        .map(|a| a.as_str().expect("string").to_owned())
        .collect()
}

/// simulate -> identify -> evaluate with `extra` simulate options, noise-free, 40 training and
/// 20 held-out poses of the JAKA Zu 18 with preset errors: the identify and evaluate JSON.
fn round_trip(dir: &Path, name: &str, extra: &[&str]) -> (Value, Value) {
    let data = p(dir, &format!("{name}.csv"));
    let model = p(dir, &format!("{name}.toml"));
    let sim = json(
        &[
            &[
                "simulate",
                "--robot",
                "jaka-zu18",
                "--poses",
                "60",
                "--out",
                s(&data),
                "--json",
            ][..],
            extra,
        ]
        .concat(),
    );
    let args = simulated_identify_args(&sim);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let id = json(
        &[
            &[
                "identify",
                "--robot",
                "jaka-zu18",
                "--data",
                s(&data),
                "--train",
                "40",
                "--out",
                s(&model),
                "--json",
            ][..],
            &args,
        ]
        .concat(),
    );
    // evaluate reads the targets from the model file: no --tool.
    let eval_args: Vec<&str> = args
        .chunks(2)
        .filter(|c| c[0] != "--tool")
        .flatten()
        .copied()
        .collect();
    let ev = json(
        &[
            &[
                "evaluate",
                "--model",
                s(&model),
                "--data",
                s(&data),
                "--json",
            ][..],
            &eval_args,
        ]
        .concat(),
    );
    (id, ev)
}

/// Several targets per pose through the CLI: 3 points on a 200 mm plate, noise-free; every
/// target's held-out RMS at the rounding level, in identify's validation and in evaluate.
#[test]
fn multi_target_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let (id, ev) = round_trip(dir.path(), "plate", &["--targets", "3", "--plate", "200"]);
    assert_eq!(id["train_poses"], 40, "{id}");
    assert_eq!(id["train_samples"], 120, "{id}");
    for (what, v, n) in [("held-out", &id["validation"], 20), ("evaluate", &ev, 60)] {
        let targets = v["targets"].as_array().expect("per-target statistics");
        assert_eq!(targets.len(), 3, "{v}");
        assert_eq!(v["n"], 3 * n, "{v}");
        let rms: Vec<f64> = targets
            .iter()
            .map(|t| t["rms_mm"].as_f64().unwrap())
            .collect();
        let before: Vec<f64> = targets
            .iter()
            .map(|t| t["before"]["rms_mm"].as_f64().unwrap())
            .collect();
        println!("3 targets, {what}: RMS per target {rms:?} mm (nominal {before:?} mm)");
        for (t, r) in targets.iter().zip(&rms) {
            assert_eq!(t["n"], n, "{t}");
            assert!(*r < 1e-9, "{what}: {t}");
        }
        assert!(before.iter().all(|b| *b > 0.1), "{before:?}");
        assert!(v["rms_mm"].as_f64().unwrap() < 1e-9, "{v}");
    }
}

/// Full-pose data through the CLI, noise-free, in each orientation format (rpy-deg with 3
/// targets): positions and orientations at the rounding level after, not before.
#[test]
fn full_pose_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    for (format, targets) in [
        ("quat-wxyz", "1"),
        ("euler-xyz-intrinsic-deg", "1"),
        ("rpy-deg", "3"),
        ("rotvec", "1"),
    ] {
        let (id, ev) = round_trip(
            dir.path(),
            format,
            &[
                "--orientation",
                "--orientation-format",
                format,
                "--targets",
                targets,
            ],
        );
        for (what, v) in [("held-out", &id["validation"]), ("evaluate", &ev)] {
            let pos = v["rms_mm"].as_f64().unwrap();
            let rot = v["rotation"]["rms_deg"].as_f64().unwrap();
            let rot_before = v["before"]["rotation"]["rms_deg"].as_f64().unwrap();
            println!(
                "{format}, {targets} target(s), {what}: RMS {pos:.3e} mm, orientation RMS {rot:.3e} deg (nominal {rot_before:.4} deg)"
            );
            assert!(pos < 1e-9, "{format} {what}: {v}");
            assert!(rot < 1e-9, "{format} {what}: {v}");
            assert!(rot_before > 0.01, "{format} {what}: {v}");
            assert_eq!(v["targets"].is_array(), targets == "3", "{v}");
        }
    }
}

/// Bad multi-target and orientation input: one clear error naming the option or the cell.
#[test]
fn targets_and_orientations_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = p(dir.path(), "m.toml");
    let csv = p(dir.path(), "d.csv");
    let q = "0.1,1.2,0.5,0.3,1.0,-0.4";
    let write = |text: &str| std::fs::write(&csv, text).unwrap();
    let identify = |extra: &[&str]| {
        fails(
            &[
                &[
                    "identify",
                    "--robot",
                    "jaka-zu18",
                    "--data",
                    s(&csv),
                    "--out",
                    s(&out),
                ][..],
                extra,
            ]
            .concat(),
        )
    };
    let header = "q1,q2,q3,q4,q5,q6,x,y,z,x2,y2,z2,qw,qx,qy,qz,sp,sr";
    write(&format!(
        "{header}\n{q},1,2,3,4,5,6,1,0,0,0,0.01,0.002\n{q},1,2,3,4,,6,1,0,0,0,0.01,0.002\n"
    ));
    let two = ["--position", "x,y,z", "--position", "x2,y2,z2"];
    // One --tool for two targets; counts that differ.
    let e = identify(&[&two[..], &["--tool", "0,0,10"]].concat());
    assert!(e.contains("one --tool for 2 --position targets"), "{e}");
    let e = identify(
        &[
            &two[..],
            &["--tool", "0,0,10", "--tool", "0,50,10", "--tool", "0,0,60"],
        ]
        .concat(),
    );
    assert!(
        e.contains("--tool given 3 times, --position 2 times"),
        "{e}"
    );
    // A missing target cell: file, line and column.
    let e = identify(&[&two[..], &["--tool", "0,0,10", "--tool", "50,0,10"]].concat());
    assert!(
        e.contains("d.csv: line 3, column 11 (`y2`): empty cell"),
        "{e}"
    );
    // A quaternion off norm 1.
    write(&format!(
        "{header}\n{q},1,2,3,4,5,6,1,0,0,0,0.01,0.002\n{q},1,2,4,4,5,6,1.01,0,0,0,0.01,0.002\n"
    ));
    let orient = [
        "--orientation",
        "qw,qx,qy,qz",
        "--orientation-format",
        "quat-wxyz",
    ];
    let e = identify(&orient);
    assert!(
        e.contains("d.csv: line 3, column 13 (`qw`)") && e.contains("norm 1.01"),
        "{e}"
    );
    // A zero orientation standard deviation, and one without --position-std.
    write(&format!(
        "{header}\n{q},1,2,3,4,5,6,1,0,0,0,0.01,0.002\n{q},1,2,4,4,5,6,1,0,0,0,0.01,0\n"
    ));
    let e = identify(
        &[
            &orient[..],
            &["--position-std", "sp", "--orientation-std", "sr"],
        ]
        .concat(),
    );
    assert!(
        e.contains("d.csv: line 3, column 18 (`sr`): a standard deviation must be above 0 rad"),
        "{e}"
    );
    let e = identify(&[&orient[..], &["--orientation-std", "sr"]].concat());
    assert!(e.contains("--orientation-std needs --position-std"), "{e}");
    // Three orientation columns for a quaternion; a format without columns.
    let e = identify(&[
        "--orientation",
        "qx,qy,qz",
        "--orientation-format",
        "quat-wxyz",
    ]);
    assert!(e.contains("needs 4 columns, got 3"), "{e}");
}

/// Full-pose identification of the real UR10 (skipped without `../shared`): Series B with its
/// T-Mac orientations (`measurement_rx/_ry/_rz`, intrinsic x-y-z Euler angles in degrees), the
/// worked example's split, each row weighted by its standard deviation columns (position and
/// orientation, so that `mm_per_rad = sigma_mm / sigma_rad` of the row); against the
/// position-only fit on the 1195 held-out poses, and on Series A re-registered (base and tool
/// rotation: `evaluate --refit-base --orientation ...`).
#[test]
fn ur10_full_pose_series_a_and_b() {
    let Some(shared) = shared(&[
        "datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv",
        "datasets/ipa_ur10_laser_tracker/Series_A/measurements_grid.csv",
        "urdf/ur10.urdf",
    ]) else {
        return;
    };
    let (b, a) = (
        shared
            .join("datasets/ipa_ur10_laser_tracker/Series_B/measurements_joint_configurations.csv"),
        shared.join("datasets/ipa_ur10_laser_tracker/Series_A/measurements_grid.csv"),
    );
    let urdf = shared.join("urdf/ur10.urdf");
    let tmp = tempfile::tempdir().unwrap();
    let orient = [
        "--orientation",
        "measurement_rx,measurement_ry,measurement_rz",
        "--orientation-format",
        "euler-xyz-intrinsic-deg",
    ];
    let weights = [
        "--position-std",
        "measurement_std_x,measurement_std_y,measurement_std_z",
        "--orientation-std",
        "measurement_std_rx,measurement_std_ry,measurement_std_rz",
    ];
    let mut rows = Vec::new();
    for (name, extra) in [
        ("position only", Vec::new()),
        ("full pose", [&orient[..], &weights[..]].concat()),
    ] {
        let model = p(tmp.path(), &format!("{}.toml", name.replace(' ', "-")));
        let v = ur10_identify(&urdf, &b, &model, &extra);
        let val = &v["validation"];
        assert_eq!(val["n"], 1195);
        let e = json(
            &[
                &[
                    "evaluate",
                    "--model",
                    s(&model),
                    "--data",
                    s(&a),
                    "--refit-base",
                    "--json",
                ][..],
                &orient[..],
            ]
            .concat(),
        );
        let rot = |v: &Value| v["rotation"]["rms_deg"].as_f64().unwrap_or(f64::NAN);
        let row = (
            val["rms_mm"].as_f64().unwrap(),
            rot(val),
            rot(&val["before"]),
            e["rms_mm"].as_f64().unwrap(),
            rot(&e),
            rot(&e["before"]),
        );
        println!(
            "UR10 {name}: Series B held out {:.4} mm, orientation {:.4} deg (registered nominal {:.4} deg); Series A re-registered {:.4} mm, orientation {:.4} deg (registered nominal {:.4} deg)",
            row.0, row.1, row.2, row.3, row.4, row.5
        );
        rows.push(row);
    }
    let (pos, full) = (rows[0], rows[1]);
    assert!(full.0 <= 1.03 * pos.0, "{} vs {}", full.0, pos.0);
    assert!(
        full.1 < full.2,
        "Series B orientation: {} vs {}",
        full.1,
        full.2
    );
    assert!(
        full.4 < full.5,
        "Series A orientation: {} vs {}",
        full.4,
        full.5
    );
    assert!(
        full.4 < pos.4,
        "Series A orientation: {} vs {}",
        full.4,
        pos.4
    );
}

/// A probe mounted at -90 deg about z from the model's tool frame (as the UR10's T-Mac is):
/// simulated with that tool rotation, identified from the model without it. `identify`
/// registers the mounting from the orientations (the fit starts within its 3 deg guard) and
/// recovers the truth; the targets are points of the measured frame (their offsets in its
/// axes), the tool point in the model's tool frame.
#[test]
fn full_pose_registers_a_rotated_probe() {
    let dir = tempfile::tempdir().unwrap();
    let nominal = p(dir.path(), "zu18.toml");
    ok(&["export", "--robot", "jaka-zu18", "--mdh", s(&nominal)]);
    let text = std::fs::read_to_string(&nominal).unwrap();
    let tool = text.find("[tool]").expect("[tool]");
    let rpy = tool + text[tool..].find("rpy = ").expect("tool rpy");
    let end = rpy + text[rpy..].find('\n').unwrap();
    let rotated = p(dir.path(), "zu18-probe.toml");
    let text = format!("{}rpy = [0.0, 0.0, -90.0]{}", &text[..rpy], &text[end..]);
    std::fs::write(&rotated, text).unwrap();
    let data = p(dir.path(), "probe.csv");
    let sim = json(&[
        "simulate",
        "--mdh",
        s(&rotated),
        "--poses",
        "60",
        "--targets",
        "3",
        "--plate",
        "150",
        "--orientation",
        "--orientation-format",
        "rpy-deg",
        "--out",
        s(&data),
        "--json",
    ]);
    // Target 1 in the model's tool frame (turned by -90 deg about z: (x, y) -> (y, -x)), the
    // others at their offsets from it in the probe's axes.
    let t: Vec<[f64; 3]> = serde_json::from_value(sim["targets_mm"].clone()).unwrap();
    let first = [t[0][1], -t[0][0], t[0][2]];
    let tools: Vec<String> = t
        .iter()
        .map(|p| {
            (0..3)
                .map(|a| format!("{:?}", first[a] + p[a] - t[0][a]))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let model = p(dir.path(), "probe-cal.toml");
    let mut args = vec![
        "identify",
        "--robot",
        "jaka-zu18",
        "--data",
        s(&data),
        "--train",
        "40",
        "--orientation",
        "roll,pitch,yaw",
        "--orientation-format",
        "rpy-deg",
        "--out",
        s(&model),
        "--json",
    ];
    for (k, tool) in tools.iter().enumerate() {
        let cols = ["x,y,z", "x2,y2,z2", "x3,y3,z3"][k];
        args.extend(["--position", cols, "--tool", tool.as_str()]);
    }
    let v = json(&args);
    let val = &v["validation"];
    let (pos, rot) = (
        val["rms_mm"].as_f64().unwrap(),
        val["rotation"]["rms_deg"].as_f64().unwrap(),
    );
    println!("rotated probe, 3 targets: held-out RMS {pos:.3e} mm, orientation {rot:.3e} deg");
    assert!(pos < 1e-9 && rot < 1e-9, "{val}");
    let text = std::fs::read_to_string(&model).unwrap();
    let tool = &text[text.find("[tool]").unwrap()..];
    let line = tool.lines().find(|l| l.starts_with("rpy = ")).unwrap();
    let z: f64 = line
        .trim_end_matches(']')
        .rsplit(", ")
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((z + 90.0).abs() < 0.5, "{line}");
}

/// `plan` copies the chosen rows of a candidates file byte for byte, a record whose quoted cell
/// holds a line break whole.
#[test]
fn plan_copies_multi_line_records_whole() {
    let dir = tempfile::tempdir().unwrap();
    let sampled = p(dir.path(), "sampled.csv");
    let base = ["plan", "--robot", "jaka-zu18-paper", "--select", "30"];
    let mut args = base.to_vec();
    args.extend_from_slice(&["--sample", "40", "--out", s(&sampled)]);
    ok(&args);
    let text = std::fs::read_to_string(&sampled).unwrap();
    let mut lines = text.lines();
    let mut cands = format!("{},note\n", lines.next().unwrap());
    for (k, row) in lines.enumerate() {
        let note = if k == 3 { "\"two\nlines\"" } else { "plain" };
        cands.push_str(&format!("{row},{note}\n"));
    }
    let input = p(dir.path(), "cands.csv");
    std::fs::write(&input, &cands).unwrap();
    let out = p(dir.path(), "out.csv");
    let mut args = base.to_vec();
    args.extend_from_slice(&["--candidates", s(&input), "--out", s(&out)]);
    ok(&args);
    let got = std::fs::read_to_string(&out).unwrap();
    assert_eq!(got.lines().count(), 32, "{got}");
    assert!(got.contains(",\"two\nlines\"\n"), "{got}");
}
