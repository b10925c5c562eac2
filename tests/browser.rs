//! The report as a reader's browser shows it: headless Chromium (Debian's
//! `chromium`, provisioned with the peers) opens `index.html`, and the
//! test reads back what the browser built — the DOM after parsing, a
//! screenshot and the console — not our own markup. Every figure must
//! hold a rendered SVG with drawn content, no resource may fail to load,
//! the console must stay free of errors, and the page must stay within
//! reason. Runs on the quick report it builds with the peers, as the
//! README's main command does (so the crosscheck picture is in it); set `RUBBERDEM_REPORT_DIR`
//! to a folder written by `rubberdem report --full` to check that one too.
#![cfg(feature = "crosscheck")]

use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> PathBuf {
    if rubberdem::peers::chromium().is_none() {
        rubberdem::peers::provision::provision(&mut |m| eprintln!("{m}"))
            .unwrap_or_else(|e| panic!("chromium could not be installed: {e}"));
    }
    rubberdem::peers::chromium().expect("chromium: apt-get install -y chromium")
}

fn headless(dir: &Path, args: &[&str]) -> std::process::Output {
    let page = format!("file://{}", dir.join("index.html").display());
    Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!(
            "--user-data-dir={}",
            dir.join(".chromium-profile").display()
        ))
        .args(args)
        .arg(page)
        .output()
        .expect("chromium runs")
}

/// Checks one report folder as the browser shows it.
fn check(dir: &Path) {
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    // One self-contained page: a few MB at most (today ~1 MB).
    assert!(
        html.len() < 20_000_000,
        "index.html is {} bytes",
        html.len()
    );
    let figures_in_source = html.matches("<figure ").count();
    assert!(figures_in_source >= 12, "{figures_in_source} figures");

    // The DOM the browser built from the page (its HTML parser, not ours).
    let dom = headless(dir, &["--dump-dom"]);
    assert!(dom.status.success(), "chromium --dump-dom failed");
    let dom_text = String::from_utf8_lossy(&dom.stdout).to_string();
    let figures: Vec<&str> = dom_text.split("<figure ").skip(1).collect();
    assert_eq!(figures.len(), figures_in_source, "figures lost in parsing");
    for f in &figures {
        let body = &f[..f.find("</figure>").expect("figure closed")];
        let id = body.split('"').nth(1).unwrap_or("?");
        let svgs: Vec<&str> = body.split("<svg").skip(1).collect();
        assert!(!svgs.is_empty(), "{id}: no SVG in the rendered figure");
        for svg in svgs {
            let drawn = [
                "<path",
                "<polyline",
                "<circle",
                "<rect",
                "<line",
                "<polygon",
            ]
            .iter()
            .map(|t| svg.matches(t).count())
            .sum::<usize>();
            let text = svg.matches("<text").count();
            assert!(
                drawn >= 10 && text >= 4,
                "{id}: an empty or broken SVG ({drawn} shapes, {text} labels)"
            );
        }
    }
    let stderr = String::from_utf8_lossy(&dom.stderr);
    for line in stderr.lines() {
        assert!(
            !(line.contains("CONSOLE") && (line.contains("ERROR") || line.contains("Uncaught")))
                && !line.contains("Failed to load resource")
                && !line.contains("net::ERR_"),
            "browser console: {line}"
        );
    }

    // A screenshot a reader would see: the first two screens.
    let shot = dir.join(".browser-screenshot.png");
    let out = headless(
        dir,
        &[
            "--window-size=1280,2400",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    assert!(out.status.success(), "chromium --screenshot failed");
    let png = std::fs::read(&shot).expect("screenshot written");
    assert_eq!(&png[1..4], b"PNG", "not a PNG");
    // A blank 1280×2400 page compresses to a few kB; text, tables and
    // plots make hundreds.
    assert!(
        png.len() > 100_000,
        "screenshot of {} bytes: a blank page?",
        png.len()
    );
    let _ = std::fs::remove_file(&shot);
    let _ = std::fs::remove_dir_all(dir.join(".chromium-profile"));
}

#[test]
fn the_report_renders_in_a_real_browser() {
    let dir = std::env::temp_dir().join(format!("rubberdem-browser-{}", std::process::id()));
    chromium();
    rubberdem::peers::provision::provision(&mut |m| eprintln!("{m}")).expect("peers installed");
    let status = Command::new(env!("CARGO_BIN_EXE_rubberdem"))
        .args(["report", "--out"])
        .arg(&dir)
        .status()
        .unwrap();
    assert!(status.success());
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(
        html.contains("id=\"figure-crosscheck\""),
        "the crosscheck picture is missing (peers not run?)"
    );
    check(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    if let Some(full) = std::env::var_os("RUBBERDEM_REPORT_DIR") {
        check(Path::new(&full));
    }
}
