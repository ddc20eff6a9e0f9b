//! report.html in a real browser: Debian's headless Chromium loads a small run's page from disk,
//! its script runs without an error, the tables, chart, pictures and filters are there, and it
//! takes a screenshot. `make test` installs Chromium when it is missing (`make browser`).

mod browser;

use browser::{browse, url};
use std::path::PathBuf;
use std::process::Command;

fn small_run_with_pictures() -> PathBuf {
    let base = std::env::temp_dir().join(format!("langgrasp-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let scenes = base.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let mut scene: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(langgrasp::scene::default_dir().join("scene_01.json")).unwrap(),
    )
    .unwrap();
    scene["instructions"].as_array_mut().unwrap().truncate(3);
    std::fs::write(scenes.join("scene_01.json"), scene.to_string()).unwrap();
    let out = base.join("run");
    let run = Command::new(env!("CARGO_BIN_EXE_langgrasp"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["bench", "--scenes", scenes.to_str().unwrap(), "--images"])
        .args(["--method", "ours-mask", "--method", "ingress"])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    out
}

#[test]
fn the_report_opens_in_headless_chromium_with_its_tables_chart_pictures_and_filters() {
    let run = small_run_with_pictures();
    let page = url(&run.join("report.html"));
    let (dom, log) = browse(&page, &["--dump-dom"]);
    assert!(
        dom.contains("data-ready=\"yes\""),
        "the script ran to its end:\n{log}"
    );
    assert!(
        dom.contains("<pre id=\"errors\"></pre>"),
        "no script error: {dom}"
    );
    assert!(!log.contains("Uncaught"), "{log}");
    for part in [
        "<table id=\"summary\"",
        "<svg id=\"chart\"",
        "<table id=\"methods\"",
        "<table id=\"episodes\"",
    ] {
        assert!(dom.contains(part), "{part}");
    }
    assert!(dom.matches("<rect").count() >= 8, "bars drawn");
    assert_eq!(
        dom.matches("<img src=\"images/").count(),
        6,
        "a picture per episode"
    );
    assert!(dom.contains("6 of 6 episodes shown"));

    // A filter from the link: only ingress's episodes stay.
    let (filtered, _) = browse(&format!("{page}#method=ingress"), &["--dump-dom"]);
    assert!(filtered.contains("3 of 6 episodes shown"), "{filtered}");
    let hidden: Vec<&str> = filtered
        .lines()
        .filter(|l| l.starts_with("<tr data-method") && l.contains("hidden=\"\""))
        .collect();
    assert_eq!(hidden.len(), 3, "{filtered}");
    assert!(
        hidden
            .iter()
            .all(|l| l.contains("data-method=\"ours-mask\""))
    );

    let shot = run.join("report.png");
    let (_, log) = browse(
        &page,
        &[
            "--window-size=1280,1600",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    let bytes = std::fs::metadata(&shot).map(|m| m.len()).unwrap_or(0);
    assert!(
        bytes > 20_000,
        "a screenshot with content ({bytes} bytes): {log}"
    );

    // Without pictures the rows are there, without thumbnails.
    std::fs::remove_dir_all(run.join("images")).unwrap();
    let again = Command::new(env!("CARGO_BIN_EXE_langgrasp"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["report", run.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let (bare, _) = browse(&page, &["--dump-dom"]);
    assert!(bare.contains("6 of 6 episodes shown"));
    assert_eq!(bare.matches("<img").count(), 0);
}
