//! The table file: save → load bit-exact, and every bad-file case is an
//! input error (exit status 2 through the binary) naming the file and problem.

mod support;

use edgas::contact::Pair;
use edgas::rule::file::{from_slice, load, save, to_json};
use edgas::rule::{BuildOptions, Lookup, RuleTable, build};
use std::path::PathBuf;
use std::process::Command;

fn small_table() -> RuleTable {
    // The seed's Fig. 4 dashpot, coarse (the file format does not care).
    let (pair, law) = support::fig4_dashpot();
    let mut options = BuildOptions::new(0.5, 4.0);
    options.resolution = Some((8, 8));
    options.random_checks = 10;
    build(&pair, &law, &options, None).unwrap()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("edgas-table-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn save_then_load_is_bit_exact() {
    let table = small_table();
    let path = temp("exact.json");
    save(&table, &path).unwrap();
    let back = load(&path).unwrap();
    // Reference: the table in memory; every stored f64 must come back identical.
    assert_eq!(back, table);
    for k in 0..200 {
        let (e, v) = (
            k as f64 / 200.0,
            0.5 + 3.5 * ((k * 37) % 200) as f64 / 200.0,
        );
        let (Lookup::Table(a), Lookup::Table(b)) = (table.lookup(e, v), back.lookup(e, v)) else {
            panic!()
        };
        assert_eq!(a.velocity[0].to_bits(), b.velocity[0].to_bits());
        assert_eq!(a.velocity[1].to_bits(), b.velocity[1].to_bits());
        assert_eq!(a.release_time.to_bits(), b.release_time.to_bits());
    }
    // Writing again gives the same bytes (deterministic text).
    assert_eq!(
        to_json(&back).unwrap(),
        std::fs::read_to_string(&path).unwrap()
    );
}

/// Each bad file: (name, contents, a phrase the message must hold).
fn bad_files() -> Vec<(&'static str, String, &'static str)> {
    let text = to_json(&small_table()).unwrap();
    // One base64 character of the first node's first f64 changed (a valid
    // character, so only the checksum can tell).
    let mut first_data_row = text.clone();
    let at = first_data_row.find("\"data\": \"").unwrap() + "\"data\": \"".len() + 5;
    let old = first_data_row.as_bytes()[at];
    first_data_row.replace_range(at..at + 1, if old == b'A' { "B" } else { "A" });
    // A version-1 file (decimal rows): refused with the hint to rebuild.
    let version_1 = text
        .replace("\"version\": 2,", "\"version\": 1,")
        .replace("\"encoding\": \"base64-f64-le\",\n", "");
    let at = version_1.find("\"data\": \"").unwrap();
    let version_1 = format!(
        "{}\"data\": [\n    [0.0, 0.0, 1.0, 0.0, 1.0]\n  ]\n}}\n",
        &version_1[..at]
    );
    vec![
        ("corrupt.json", "{ this is not json".to_string(), "corrupt"),
        (
            "truncated.json",
            text[..text.len() / 2].to_string(),
            "truncated",
        ),
        (
            "version.json",
            text.replace("\"version\": 2,", "\"version\": 3,"),
            "version 3 is not supported",
        ),
        ("version-1.json", version_1, "rebuild the table"),
        (
            "bad-base64.json",
            text.replacen("\"data\": \"", "\"data\": \"!", 1),
            "not valid base64",
        ),
        (
            "format.json",
            text.replace("\"edgas-rule-table\"", "\"something-else\""),
            "not an edgas rule table",
        ),
        (
            "model.json",
            text.replace("\"linear-dashpot\"", "\"hookean\""),
            "hookean",
        ),
        (
            "law.json",
            text.replace("\"stiffness\": 150000.0", "\"stiffness\": -1.0"),
            "stiffness",
        ),
        ("edited.json", first_data_row, "checksum mismatch"),
        ("empty.json", String::new(), "truncated"),
    ]
}

#[test]
fn bad_files_are_input_errors_naming_the_problem() {
    for (name, contents, phrase) in bad_files() {
        let err = from_slice(contents.as_bytes()).expect_err(name);
        assert!(matches!(err, edgas::Error::Input(_)), "{name}: {err}");
        assert!(
            err.to_string().contains(phrase),
            "{name}: '{err}' lacks '{phrase}'"
        );
        let path = temp(name);
        std::fs::write(&path, &contents).unwrap();
        let err = load(&path).expect_err(name).to_string();
        assert!(
            err.contains(name),
            "{name}: message does not name the file: {err}"
        );
    }
    let err = load(&temp("missing.json"))
        .expect_err("missing")
        .to_string();
    assert!(err.contains("missing.json"));
}

#[test]
fn bad_files_exit_with_status_2_through_the_binary() {
    for (name, contents, phrase) in bad_files() {
        let path = temp(&format!("cli-{name}"));
        std::fs::write(&path, &contents).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
            .args(["table", "show"])
            .arg(&path)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{name}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains(phrase) && stderr.contains(name),
            "{name}: {stderr}"
        );
    }
}

#[test]
fn a_table_for_another_model_is_refused() {
    let table = small_table();
    let pair = support::fig4_pair();
    let other = support::fig4_law(999.0);
    let err = table.matches(&pair, &other).expect_err("other damping");
    assert!(matches!(err, edgas::Error::Input(_)) && err.to_string().contains("built for"));
    let other_pair = Pair::equal(0.2, 1140.0).unwrap();
    assert!(
        table
            .matches(&other_pair, &support::fig4_law(1000.0))
            .is_err()
    );
    assert!(table.matches(&pair, &support::fig4_law(1000.0)).is_ok());
}
