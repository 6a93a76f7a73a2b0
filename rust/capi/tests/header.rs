//! The committed header `include/pmsm_fcs.h` is what cbindgen generates from this crate's
//! source with `rust/capi/cbindgen.toml`, byte for byte; the test fails (printing the
//! differing lines and the command that regenerates the header) when it is not.
//!
//! Regenerate the header, from the repository root:
//!
//! ```text
//! PMSM_FCS_WRITE_HEADER=1 cargo test -p pmsm-fcs-capi --test header
//! ```
//!
//! cbindgen runs here as a library (a pinned dev-dependency without its command line), on
//! `src/lib.rs` and the modules it declares: no `cargo install`, no `cargo metadata`.

use std::path::{Path, PathBuf};

const REGENERATE: &str = "PMSM_FCS_WRITE_HEADER=1 cargo test -p pmsm-fcs-capi --test header";

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn header_path() -> PathBuf {
    crate_dir().join("../../include/pmsm_fcs.h")
}

/// The header as cbindgen generates it from the source now.
fn generate() -> Vec<u8> {
    let dir = crate_dir();
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml"))
        .unwrap_or_else(|e| panic!("rust/capi/cbindgen.toml: {e}"));
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .unwrap_or_else(|e| panic!("cbindgen could not parse rust/capi/src: {e}"));
    let mut out = Vec::new();
    bindings.write(&mut out);
    out
}

/// A line diff of `got` (committed, `-`) to `want` (generated, `+`): the longest common
/// subsequence of lines (the header has a few hundred, so the table is small), printed as
/// hunks with two lines of context, at most `MAX_LINES` lines in all.
fn diff(want: &str, got: &str) -> String {
    const CONTEXT: usize = 2;
    const MAX_LINES: usize = 120;
    let (a, b): (Vec<&str>, Vec<&str>) = (got.lines().collect(), want.lines().collect());
    let (n, m) = (a.len(), b.len());
    // lcs[i][j]: the longest common subsequence of a[i..] and b[j..].
    let mut lcs = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    // The edit script: (' ' | '-' | '+', line number in the committed file, text).
    let mut ops: Vec<(char, usize, &str)> = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < n || j < m {
        if i < n && j < m && a[i] == b[j] {
            ops.push((' ', i + 1, a[i]));
            i += 1;
            j += 1;
        } else if j < m && (i == n || lcs[i][j + 1] >= lcs[i + 1][j]) {
            ops.push(('+', i + 1, b[j]));
            j += 1;
        } else {
            ops.push(('-', i + 1, a[i]));
            i += 1;
        }
    }
    let changed: Vec<usize> = (0..ops.len()).filter(|&k| ops[k].0 != ' ').collect();
    if changed.is_empty() {
        return "(the lines agree: line endings or the final newline differ)\n".into();
    }
    let mut out =
        String::from("--- include/pmsm_fcs.h (committed)\n+++ generated from rust/capi/src\n");
    let mut printed = 0;
    let mut last_end = 0;
    for &k in &changed {
        let from = k.saturating_sub(CONTEXT).max(last_end);
        if from > last_end || last_end == 0 {
            out.push_str(&format!("@@ line {} @@\n", ops[from].1));
        }
        let to = (k + CONTEXT + 1).min(ops.len());
        for op in &ops[from.max(last_end)..to] {
            if printed == MAX_LINES {
                out.push_str("... (more)\n");
                return out;
            }
            out.push_str(&format!("{}{}\n", op.0, op.2));
            printed += 1;
        }
        last_end = to;
    }
    out
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
}

#[test]
fn the_committed_header_is_the_generated_one() {
    let generated = generate();
    let path = header_path();
    if std::env::var_os("PMSM_FCS_WRITE_HEADER").is_some_and(|v| v == "1") {
        write(&path, &generated);
        eprintln!("wrote {}", path.display());
        return;
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    if committed != generated {
        panic!(
            "include/pmsm_fcs.h is not what rust/capi/src generates (cbindgen {}, \
             rust/capi/cbindgen.toml):\n{}\nRegenerate it from the repository root with\n  \
             {REGENERATE}\nand commit the result.",
            "0.29.4",
            diff(
                &String::from_utf8_lossy(&generated),
                &String::from_utf8_lossy(&committed)
            )
        );
    }
}

#[test]
fn the_generated_header_declares_the_whole_api() {
    // Guards the generator's setup (a wrong source path would give an empty header that a
    // regeneration would commit): every exported function and type is in it.
    let text = String::from_utf8(generate()).expect("the header is UTF-8");
    // Every source file of the crate: a module added later is covered without a change here.
    let mut sources = String::new();
    for entry in std::fs::read_dir(crate_dir().join("src")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "rs") {
            sources += &std::fs::read_to_string(&path).unwrap();
        }
    }
    let mut functions = 0;
    for line in sources.lines() {
        let Some(rest) = line
            .strip_prefix("pub unsafe extern \"C\" fn ")
            .or_else(|| line.strip_prefix("pub extern \"C\" fn "))
        else {
            continue;
        };
        let name = &rest[..rest.find('(').unwrap()];
        assert!(text.contains(&format!("{name}(")), "{name} missing");
        functions += 1;
    }
    assert!(functions >= 20, "found {functions} exported functions");
    for item in [
        "typedef struct PmsmFcsDecision",
        "typedef struct PmsmFcsConfig",
        "#define PMSM_FCS_MAX_HORIZON 10",
        "#define PMSM_FCS_STRATEGY_SPHERE 4",
        "#define PMSM_FCS_COST_L1 0",
        "#define PMSM_FCS_COST_L2 1",
        "uint8_t sequence[PMSM_FCS_MAX_HORIZON];",
        "bool budget_hit;",
        "uint32_t node_budget;",
    ] {
        assert!(text.contains(item), "{item} missing");
    }
}
