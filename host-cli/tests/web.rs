//! `soccerlab pen web`: the page it writes, what it refuses, the game records it verifies,
//! and the committed WebAssembly build it embeds, checked against a fresh build.

mod common;

use common::{fails_with, s, scratch, succeeds};
use std::path::Path;
use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// The committed `web/dist/soccerlab_web.wasm` is what the `soccerlab-web` crate builds to
/// now. The build goes to its own target folder (target/web-check), so it never waits on the
/// lock of the `cargo test` that runs it. Needs the wasm32-unknown-unknown target (`.ci/run`
/// installs it).
#[test]
fn web_wasm_matches_a_fresh_build() {
    let target = Path::new(ROOT).join("target/web-check");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(ROOT)
        .args([
            "build",
            "-p",
            "soccerlab-web",
            "--target",
            "wasm32-unknown-unknown",
            "--profile",
            "wasm",
            "--locked",
        ])
        .env("CARGO_TARGET_DIR", &target)
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_RUSTFLAGS")
        .output()
        .expect("runs cargo");
    assert!(
        out.status.success(),
        "building the wasm failed (is the target installed? `rustup target add wasm32-unknown-unknown`):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fresh =
        std::fs::read(target.join("wasm32-unknown-unknown/wasm/soccerlab_web.wasm")).unwrap();
    let committed = std::fs::read(Path::new(ROOT).join("web/dist/soccerlab_web.wasm")).unwrap();
    assert!(
        fresh == committed,
        "web/dist/soccerlab_web.wasm ({} bytes) is not the current build ({} bytes); rebuild it:\n  \
         cargo build -p soccerlab-web --target wasm32-unknown-unknown --profile wasm && \
         cp target/wasm32-unknown-unknown/wasm/soccerlab_web.wasm web/dist/",
        committed.len(),
        fresh.len()
    );
}

#[test]
fn the_page_is_written_once_and_replaced_only_with_force() {
    let d = scratch("web", "out");
    let out = d.join("page");
    let msg = succeeds(&["pen", "web", "--out", s(&out)]);
    assert!(msg.contains("the shipped agent"), "{msg}");
    for f in ["index.html", "app.js", "soccerlab_web.wasm", "agent.slpol"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let wasm = std::fs::read(out.join("soccerlab_web.wasm")).unwrap();
    assert_eq!(
        wasm,
        std::fs::read(Path::new(ROOT).join("web/dist/soccerlab_web.wasm")).unwrap()
    );
    fails_with(
        &["pen", "web", "--out", s(&out)],
        &["already holds files", "--force"],
    );
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    succeeds(&["pen", "web", "--out", s(&out), "--force"]);
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    // The agent read is never overwritten, even with --force.
    let agent = out.join("agent.slpol");
    fails_with(
        &[
            "pen",
            "web",
            "--agent",
            s(&agent),
            "--out",
            s(&out),
            "--force",
        ],
        &["--out"],
    );
    fails_with(&["pen", "web"], &["nothing to do"]);
    // Another agent: a policy file checked like every command checks one.
    let bad = d.join("bad.slpol");
    std::fs::write(&bad, b"not a policy").unwrap();
    fails_with(
        &["pen", "web", "--agent", s(&bad), "--out", s(&d.join("p2"))],
        &["bad.slpol", "not a soccerlab checkpoint"],
    );
    assert!(!d.join("p2").exists());
    let shipped = Path::new(ROOT).join("web/agents/pen-64x64.slpol");
    let msg = succeeds(&[
        "pen",
        "web",
        "--agent",
        s(&shipped),
        "--out",
        s(&d.join("p3")),
    ]);
    assert!(
        msg.contains("12-64-64-7 network, 1351680 training steps"),
        "{msg}"
    );
}

/// A game record as the page saves it (`soccerlab.gameLog()`).
fn record(seats: [&str; 2], preset: &str, ticks: usize, digest: &str) -> String {
    let t: Vec<String> = (0..ticks)
        .map(|k| format!("[{}, {}]", k % 8, (k * 5) % 8))
        .collect();
    format!(
        r#"{{"preset": "{preset}", "rules": "match", "seed": 4, "seats": ["{}", "{}"], "ticks": [{}], "digest": "{digest}"}}"#,
        seats[0],
        seats[1],
        t.join(", ")
    )
}

#[test]
fn page_records_are_verified_against_the_native_core() {
    let d = scratch("web", "verify");
    // The digest the native core gives for this record, from the session the page runs.
    let digest = {
        use soccerlab_web::session::{Controller, Rules, Session};
        let bytes = std::fs::read(Path::new(ROOT).join("web/agents/pen-64x64.slpol")).unwrap();
        let mut p = vec![0.0f32; soccerlab_web::MAX_PARAMS];
        let info = soccerlab_web::slpol::read(&bytes, &mut p).unwrap();
        let mut g = Session::new(soccerlab_core::pen::Preset::Classic, Rules::Match, 4);
        g.set_network(Some((info.network, &p[..info.params])));
        g.set_seat(1, Controller::NetSample).unwrap();
        for k in 0..300 {
            g.tick([(k % 8) as u32, ((k * 5) % 8) as u32]).unwrap();
        }
        format!("{:016x}", g.digest())
    };
    let good = d.join("good.json");
    std::fs::write(&good, record(["human", "sample"], "classic", 300, &digest)).unwrap();
    let msg = succeeds(&["pen", "web", "--verify", s(&good)]);
    assert!(msg.contains("bit for bit"), "{msg}");
    let wrong = d.join("wrong.json");
    std::fs::write(&wrong, record(["human", "greedy"], "classic", 300, &digest)).unwrap();
    fails_with(&["pen", "web", "--verify", s(&wrong)], &["digests differ"]);
    let junk = d.join("junk.json");
    std::fs::write(&junk, record(["human", "wizard"], "classic", 3, &digest)).unwrap();
    fails_with(
        &["pen", "web", "--verify", s(&junk)],
        &["unknown controller", "wizard"],
    );
    std::fs::write(&junk, "{}").unwrap();
    fails_with(
        &["pen", "web", "--verify", s(&junk)],
        &["not a page's game record"],
    );
}
