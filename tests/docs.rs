//! Every shell example in README.md and docs/ is run:
//! each ```sh block of README.md and docs/**/*.md (the paper's copy aside) runs line by line in a
//! fresh folder, with this build's `ftql` first on the PATH and the repository's `studies/`,
//! `results/` and `scripts/` linked into the folder, so that a block's later lines see what its
//! earlier lines wrote. Every line must exit 0. A block that cannot run here (a build, an
//! install, a cluster, a job of minutes) is marked by an HTML comment on the line before it,
//! `<!-- not run: REASON -->`, which a reader of the page does not see; a reason is required,
//! and no such note may stand inside a block, where a reader would take it for advice. A ```sh
//! block followed at once by a ```text block shows its last line's output: that line's stdout
//! must be the text, line for line (trailing spaces aside), a `…` in a shown line standing for
//! any text (a time, a rate).

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// One runnable line of a shell block.
#[derive(Debug)]
struct Example {
    line: usize,
    command: String,
}

/// A shell block's runnable lines, and the output shown for its last line (with the line the
/// shown output starts on).
#[derive(Debug, Default)]
struct Block {
    examples: Vec<Example>,
    shown: Option<(usize, String)>,
}

/// The marker of a block the test does not run, and its reason.
const NOT_RUN: &str = "<!-- not run:";

/// The ```sh blocks of a Markdown text that run here, each as its runnable lines and shown
/// output; `Err` names a `not run` without a reason, or one inside a block.
fn blocks(file: &str, text: &str) -> Result<Vec<Block>, String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim() != "```sh" {
            i += 1;
            continue;
        }
        let before = (0..i)
            .rev()
            .map(|j| lines[j].trim())
            .find(|l| !l.is_empty());
        let skipped = match before {
            Some(l) if l.starts_with(NOT_RUN) => {
                let reason = l[NOT_RUN.len()..].trim_end_matches("-->").trim();
                if reason.is_empty() {
                    return Err(format!("{file}:{}: `{NOT_RUN} -->` needs a reason", i));
                }
                true
            }
            _ => false,
        };
        let mut block = Block::default();
        i += 1;
        while i < lines.len() && !lines[i].trim().starts_with("```") {
            let line = lines[i].trim();
            if line.contains("not run:") {
                return Err(format!(
                    "{file}:{}: a `not run` note inside a block reads as advice: mark the block \
                     with `{NOT_RUN} REASON -->` on the line before it",
                    i + 1
                ));
            } else if !line.is_empty() && !line.starts_with('#') {
                block.examples.push(Example {
                    line: i + 1,
                    command: line.to_string(),
                });
            }
            i += 1;
        }
        i += 1;
        if lines.get(i).map(|l| l.trim()) == Some("```text") {
            let start = i + 2;
            let mut shown = Vec::new();
            i += 1;
            while i < lines.len() && lines[i].trim() != "```" {
                shown.push(lines[i].trim_end());
                i += 1;
            }
            block.shown = Some((start, shown.join("\n")));
        }
        if !skipped {
            out.push(block);
        }
    }
    Ok(out)
}

/// Whether `got` is the `shown` line, a `…` in it standing for any text.
fn line_matches(shown: &str, got: &str) -> bool {
    let parts: Vec<&str> = shown.split('…').collect();
    if parts.len() == 1 {
        return shown == got;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !got.starts_with(first) || !got.ends_with(last) || got.len() < first.len() + last.len() {
        return false;
    }
    let mut rest = &got[first.len()..got.len() - last.len()];
    for p in &parts[1..parts.len() - 1] {
        match rest.find(p) {
            Some(at) => rest = &rest[at + p.len()..],
            None => return false,
        }
    }
    true
}

/// Whether the printed text is the shown one, line for line.
fn output_matches(shown: &str, got: &str) -> bool {
    let (s, g): (Vec<&str>, Vec<&str>) = (
        shown.trim_end().lines().collect(),
        got.trim_end().lines().collect(),
    );
    s.len() == g.len()
        && s.iter()
            .zip(&g)
            .all(|(a, b)| line_matches(a.trim_end(), b.trim_end()))
}

/// Runs one block's lines in a fresh folder; the first failure, named by file and line.
fn run_block(file: &str, block: &Block) -> Result<(), String> {
    let dir = tempfile::tempdir().expect("temp dir");
    for sub in ["studies", "results", "scripts"] {
        std::os::unix::fs::symlink(Path::new(ROOT).join(sub), dir.path().join(sub))
            .expect("link a repository folder");
    }
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_ftql"));
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    for (k, ex) in block.examples.iter().enumerate() {
        let out = Command::new("bash")
            .arg("-c")
            .arg(&ex.command)
            .current_dir(dir.path())
            .env("PATH", &path)
            .output()
            .expect("run bash");
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            let tail: Vec<&str> = err.lines().rev().take(4).collect();
            return Err(format!(
                "{file}:{}: `{}` exited {:?}: {}",
                ex.line,
                ex.command,
                out.status.code(),
                tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
            ));
        }
        if let Some((at, shown)) = &block.shown
            && k + 1 == block.examples.len()
        {
            let got: Vec<String> = String::from_utf8_lossy(&out.stdout)
                .lines()
                .map(|l| l.trim_end().to_string())
                .collect();
            let got = got.join("\n");
            if !output_matches(shown, &got) {
                return Err(format!(
                    "{file}:{at}: the output shown for `{}` is not what it prints:\n{got}",
                    ex.command
                ));
            }
        }
    }
    Ok(())
}

fn documents() -> Vec<PathBuf> {
    let mut out = vec![Path::new(ROOT).join("README.md")];
    let mut stack = vec![Path::new(ROOT).join("docs")];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("read docs/") {
            let p = entry.unwrap().path();
            if p.is_dir() && p.file_name().is_some_and(|n| n != "paper") {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "md") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_shown_command_runs() {
    let mut failures = Vec::new();
    let mut ran = 0;
    for path in documents() {
        let name = path.strip_prefix(ROOT).unwrap().display().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        match blocks(&name, &text) {
            Err(e) => failures.push(e),
            Ok(bs) => {
                for b in bs {
                    ran += b.examples.len();
                    if let Err(e) = run_block(&name, &b) {
                        failures.push(e);
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(ran >= 20, "only {ran} example lines ran");
}

#[test]
fn a_broken_example_fails_naming_its_line() {
    let text = "Intro.\n\n```sh\nftql bound --table1\nftql run --algo nope --seed 1\n```\n";
    let bs = blocks("x.md", text).unwrap();
    let err = run_block("x.md", &bs[0]).unwrap_err();
    assert!(
        err.starts_with("x.md:5: `ftql run --algo nope --seed 1`"),
        "{err}"
    );
    let shown = "```sh\nftql envs\n```\n```text\n| --env | Gymnasium id | actions |\n```\n";
    let bs = blocks("z.md", shown).unwrap();
    let err = run_block("z.md", &bs[0]).unwrap_err();
    assert!(
        err.starts_with("z.md:5: the output shown for `ftql envs`"),
        "{err}"
    );
    let unexplained = "<!-- not run: -->\n```sh\nftql run --seeds 100000\n```\n";
    assert!(
        blocks("y.md", unexplained)
            .unwrap_err()
            .contains("needs a reason")
    );
    let inside = "```sh\nftql run --seeds 100000   # not run: minutes\n```\n";
    assert!(
        blocks("w.md", inside)
            .unwrap_err()
            .contains("reads as advice")
    );
    let marked = "<!-- not run: minutes -->\n\n```sh\nftql run --seeds 100000\n```\n";
    assert!(blocks("v.md", marked).unwrap().is_empty());
}

#[test]
fn a_shown_ellipsis_stands_for_any_text() {
    assert!(line_matches(
        "run 596191 steps in … s, … M steps/s",
        "run 596191 steps in 0.03 s, 21.3 M steps/s"
    ));
    assert!(!line_matches(
        "run 596191 steps in … s",
        "run 596190 steps in 0.03 s"
    ));
    assert!(line_matches("no ellipsis", "no ellipsis"));
    assert!(!output_matches("a\nb", "a"));
}

/// The times the docs state come from docs/guide/times.csv (`scripts/docs_times.py`, tied by
/// scripts/check_claims.py); each of its commands must still be written in the docs word for
/// word, so that a changed command cannot keep an old time.
#[test]
fn every_timed_command_is_still_in_the_docs() {
    let times = std::fs::read_to_string(Path::new(ROOT).join("docs/guide/times.csv")).unwrap();
    let docs: String = documents()
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let mut rdr = csv::Reader::from_reader(times.as_bytes());
    let mut n = 0;
    for row in rdr.records() {
        let row = row.unwrap();
        let command = row.get(1).unwrap();
        assert!(
            docs.contains(command),
            "docs/guide/times.csv times `{command}`, which no page shows: re-measure (scripts/docs_times.py)"
        );
        n += 1;
    }
    assert!(n > 0);
}
