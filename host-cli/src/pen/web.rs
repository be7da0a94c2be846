//! `soccerlab pen web`: the browser page (Pen Football on the core, compiled to
//! WebAssembly) written to a folder or served on localhost.
//!
//! The page is four files, all embedded in this binary (nothing is built when the command
//! runs, and a fresh clone needs no wasm toolchain to use it):
//!
//! | file | from |
//! |---|---|
//! | `index.html`, `app.js` | `web/page/` |
//! | `soccerlab_web.wasm` | `web/dist/`, the committed build of the `soccerlab-web` crate (host-cli's test `web_wasm_matches_a_fresh_build` rebuilds it and compares the bytes) |
//! | `agent.slpol` | the chosen policy file, or the shipped agent `web/agents/pen-64x64.slpol` |
//!
//! The server is a small static one on `std::net`: GET and HEAD of those four paths (`/`
//! is `index.html`), one thread per connection, `Connection: close`, bound to 127.0.0.1 only.

use anyhow::{Context, Result, bail};
use soccerlab_std::fsutil;
use soccerlab_std::pen::agents::policy_path;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// The page's HTML.
pub const INDEX_HTML: &str = include_str!("../../../web/page/index.html");
/// The page's script.
pub const APP_JS: &str = include_str!("../../../web/page/app.js");
/// The core for the browser (`soccerlab-web` built with the `wasm` profile).
pub const WASM: &[u8] = include_bytes!("../../../web/dist/soccerlab_web.wasm");
/// The agent soccerlab trained itself (web/agents/README.md says how to reproduce it).
pub const SHIPPED_AGENT: &[u8] = include_bytes!("../../../web/agents/pen-64x64.slpol");

/// One file of the page.
#[derive(Clone, Debug)]
pub struct File {
    /// Its name (and URL path without the leading `/`).
    pub name: &'static str,
    /// Its `Content-Type`.
    pub mime: &'static str,
    /// Its bytes.
    pub bytes: Vec<u8>,
}

/// The page's files with `agent` (a policy file's bytes).
pub fn page(agent: Vec<u8>) -> Vec<File> {
    vec![
        File {
            name: "index.html",
            mime: "text/html; charset=utf-8",
            bytes: INDEX_HTML.as_bytes().to_vec(),
        },
        File {
            name: "app.js",
            mime: "text/javascript; charset=utf-8",
            bytes: APP_JS.as_bytes().to_vec(),
        },
        File {
            name: "soccerlab_web.wasm",
            mime: "application/wasm",
            bytes: WASM.to_vec(),
        },
        File {
            name: "agent.slpol",
            mime: "application/octet-stream",
            bytes: agent,
        },
    ]
}

/// The agent's bytes: `path` (a `.slpol` file or a run folder's `policy.slpol`, an MLP
/// or a feudal network, checked by the page's own reader) or the shipped agent; with a
/// description for the command's output.
pub fn agent_bytes(path: Option<&Path>) -> Result<(Vec<u8>, String)> {
    let (bytes, name) = match path {
        None => (
            SHIPPED_AGENT.to_vec(),
            "the shipped agent (web/agents/pen-64x64.slpol)".to_string(),
        ),
        Some(p) => {
            let file = policy_path(p);
            let bytes =
                std::fs::read(&file).with_context(|| format!("reading {}", file.display()))?;
            (bytes, file.display().to_string())
        }
    };
    let mut params = vec![0.0f32; soccerlab_web::MAX_PARAMS];
    let info = soccerlab_web::slpol::read(&bytes, &mut params)
        .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let about = format!("{name}: {}, {} training steps", info.network, info.steps);
    Ok((bytes, about))
}

/// Writes the page into `dir` under the one output rule ([`fsutil::Outputs`]): a folder that
/// already holds files is refused unless `force` (then the page's four files are replaced
/// together, [`fsutil::write_atomic_all`], and nothing else in it is touched), and `agent`
/// (the policy read) can never be overwritten.
pub fn write(dir: &Path, files: &[File], agent: Option<&Path>, force: bool) -> Result<()> {
    let mut outputs = fsutil::Outputs::new(force);
    if let Some(a) = agent {
        outputs.input(a);
    }
    let mut out = outputs.run_dir("--out", dir, None)?;
    // The four files change together (all written, then renamed), so that a kill never
    // leaves a page whose script and WebAssembly are of different builds.
    let paths: Vec<PathBuf> = files.iter().map(|f| dir.join(f.name)).collect();
    let set: Vec<(&Path, &[u8])> = paths
        .iter()
        .zip(files)
        .map(|(p, f)| (p.as_path(), f.bytes.as_slice()))
        .collect();
    fsutil::write_atomic_all(&set)?;
    out.keep();
    Ok(())
}

/// Total bytes of the page.
pub fn weight(files: &[File]) -> usize {
    files.iter().map(|f| f.bytes.len()).sum()
}

/// Binds the server (port 0: any free port) on 127.0.0.1.
pub fn bind(port: u16) -> Result<TcpListener> {
    TcpListener::bind(("127.0.0.1", port)).with_context(|| format!("listening on 127.0.0.1:{port}"))
}

/// Serves `files` on `listener` until the process ends.
pub fn serve(listener: TcpListener, files: Vec<File>) -> Result<()> {
    let files = Arc::new(files);
    for conn in listener.incoming() {
        let Ok(stream) = conn else { continue };
        let files = Arc::clone(&files);
        std::thread::spawn(move || {
            let _ = answer(stream, &files);
        });
    }
    Ok(())
}

/// The request line's method and path, once the head (up to the blank line) is read.
fn read_head(stream: &mut TcpStream) -> std::io::Result<Option<(String, String)>> {
    let mut head = Vec::new();
    let mut buf = [0u8; 1024];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") {
        if head.len() > 16 * 1024 {
            return Ok(None);
        }
        let n = stream.read(&mut buf)?;
        if n == 0 {
            return Ok(None);
        }
        head.extend_from_slice(&buf[..n]);
    }
    let text = String::from_utf8_lossy(&head);
    let line = text.lines().next().unwrap_or("");
    let mut parts = line.split(' ');
    match (parts.next(), parts.next()) {
        (Some(m), Some(p)) => Ok(Some((m.to_string(), p.to_string()))),
        _ => Ok(None),
    }
}

fn answer(mut stream: TcpStream, files: &[File]) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    stream.set_write_timeout(Some(Duration::from_secs(10)))?;
    let Some((method, target)) = read_head(&mut stream)? else {
        return respond(
            &mut stream,
            "400 Bad Request",
            "text/plain",
            b"bad request\n",
            true,
        );
    };
    let path = target.split(['?', '#']).next().unwrap_or("/");
    let name = match path {
        "/" => "index.html",
        p => p.trim_start_matches('/'),
    };
    let head_only = method == "HEAD";
    if method != "GET" && !head_only {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"GET or HEAD only\n",
            false,
        );
    }
    match files.iter().find(|f| f.name == name) {
        Some(f) => respond(&mut stream, "200 OK", f.mime, &f.bytes, !head_only),
        None => respond(
            &mut stream,
            "404 Not Found",
            "text/plain",
            b"not found\n",
            !head_only,
        ),
    }
}

fn respond(
    stream: &mut TcpStream,
    status: &str,
    mime: &str,
    body: &[u8],
    with_body: bool,
) -> std::io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes())?;
    if with_body {
        stream.write_all(body)?;
    }
    stream.flush()
}

/// A game played in the page (`window.soccerlab.gameLog()`): the settings and what the
/// people pressed each tick, with the digest the page showed after it.
#[derive(Clone, Debug, serde::Deserialize)]
pub struct GameLog {
    /// `classic` or `default`.
    pub preset: String,
    /// `match` (first to 10, 1,800 ticks) or `first-goal`.
    pub rules: String,
    /// The game's seed.
    pub seed: u64,
    /// Red's and blue's controllers (`human`, `dummy`, `random`, `atul`, `greedy`, `sample`).
    pub seats: [String; 2],
    /// The people's own-frame actions per tick (ignored for agent seats, as in the page).
    pub ticks: Vec<[u32; 2]>,
    /// The page's digest after the last tick (hex).
    pub digest: String,
}

/// Replays a page's game on the native core with the same agents (the network from
/// `agent`, a policy file's bytes) and returns the digest after it, in hex.
pub fn replay(log: &GameLog, agent: &[u8]) -> Result<String> {
    use soccerlab_web::session::{Controller, Rules, Session};
    let preset = crate::pen::parse_preset(&log.preset)?;
    let rules = match log.rules.as_str() {
        "match" => Rules::Match,
        "first-goal" => Rules::FirstGoal,
        r => bail!(
            "unknown rules {:?} (match, first-goal)",
            soccerlab_std::clip(r)
        ),
    };
    let mut params = vec![0.0f32; soccerlab_web::MAX_PARAMS];
    let info = soccerlab_web::slpol::read(agent, &mut params)
        .map_err(|e| anyhow::anyhow!("the agent's policy file: {e}"))?;
    params.truncate(info.params);
    let mut s = Session::new(preset, rules, log.seed);
    s.set_network(Some((info.network, &params)));
    for (k, name) in log.seats.iter().enumerate() {
        let c = Controller::from_name(name).with_context(|| {
            format!(
                "unknown controller {:?}; known: {}",
                soccerlab_std::clip(name),
                Controller::NAMES.join(", ")
            )
        })?;
        s.set_seat(k, c)
            .map_err(|e| anyhow::anyhow!("seat {k} ({name}): {e}"))?;
    }
    for (t, a) in log.ticks.iter().enumerate() {
        s.tick(*a)
            .map_err(|e| anyhow::anyhow!("tick {t} of the record: {e}"))?;
    }
    Ok(format!("{:016x}", s.digest()))
}

/// `pen web --verify FILE`: the native digest of the page's game against the page's.
pub fn verify(file: &Path, agent: &[u8]) -> Result<()> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let log: GameLog = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a page's game record", file.display()))?;
    let native = replay(&log, agent)?;
    println!(
        "{}: {} ticks, {} preset, {} vs {}: native digest {native}, page digest {}",
        file.display(),
        log.ticks.len(),
        log.preset,
        log.seats[0],
        log.seats[1],
        log.digest
    );
    if native != log.digest.to_ascii_lowercase() {
        bail!("the page's game does not replay on the native core: digests differ");
    }
    println!("the same game, bit for bit");
    Ok(())
}

/// What `pen web` was asked to do.
#[derive(Clone, Debug)]
pub struct Args {
    /// The agent's policy file or run folder (the shipped agent when absent).
    pub agent: Option<PathBuf>,
    /// Write the page here.
    pub out: Option<PathBuf>,
    /// Replace the page in an existing `out`.
    pub force: bool,
    /// Serve the page on localhost.
    pub serve: bool,
    /// The port (0: any free one).
    pub port: u16,
    /// Check a game record from the page against the native core instead.
    pub verify: Option<PathBuf>,
}

/// Runs `pen web`.
pub fn run(a: &Args) -> Result<()> {
    if let Some(file) = &a.verify {
        let (agent, _) = agent_bytes(a.agent.as_deref())?;
        return verify(file, &agent);
    }
    if a.out.is_none() && !a.serve {
        bail!("nothing to do: pass --out DIR to write the page, --serve to serve it, or both");
    }
    let (agent, about) = agent_bytes(a.agent.as_deref())?;
    let files = page(agent);
    if let Some(dir) = &a.out {
        write(dir, &files, a.agent.as_deref(), a.force)?;
        println!(
            "wrote {} (index.html, app.js, soccerlab_web.wasm {} bytes, agent.slpol {} bytes: {}; {} bytes in all)",
            dir.display(),
            WASM.len(),
            files[3].bytes.len(),
            about,
            weight(&files)
        );
    }
    if a.serve {
        let listener = bind(a.port)?;
        let addr = listener
            .local_addr()
            .context("reading the server's address")?;
        println!("serving Pen Football on http://{addr}/ with {about} (Ctrl-C stops)");
        std::io::stdout().flush().ok();
        serve(listener, files)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(addr: std::net::SocketAddr, req: &str) -> (String, Vec<u8>) {
        let mut s = TcpStream::connect(addr).unwrap();
        s.write_all(req.as_bytes()).unwrap();
        let mut out = Vec::new();
        s.read_to_end(&mut out).unwrap();
        let split = out.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
        let head = String::from_utf8_lossy(&out[..split]).to_string();
        (head, out[split + 4..].to_vec())
    }

    #[test]
    fn the_server_answers_the_page_and_refuses_the_rest() {
        let files = page(SHIPPED_AGENT.to_vec());
        let listener = bind(0).unwrap();
        let addr = listener.local_addr().unwrap();
        std::thread::spawn(move || serve(listener, files));
        let (h, body) = get(addr, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
        assert!(h.starts_with("HTTP/1.1 200 OK"), "{h}");
        assert!(h.contains("text/html"));
        assert_eq!(body, INDEX_HTML.as_bytes());
        let (h, body) = get(addr, "GET /soccerlab_web.wasm?x=1 HTTP/1.1\r\n\r\n");
        assert!(h.contains("application/wasm"), "{h}");
        assert_eq!(body, WASM);
        let (h, body) = get(addr, "HEAD /agent.slpol HTTP/1.1\r\n\r\n");
        assert!(
            h.contains(&format!("Content-Length: {}", SHIPPED_AGENT.len())),
            "{h}"
        );
        assert!(body.is_empty());
        let (h, _) = get(addr, "GET /../Cargo.toml HTTP/1.1\r\n\r\n");
        assert!(h.starts_with("HTTP/1.1 404"), "{h}");
        let (h, _) = get(addr, "POST / HTTP/1.1\r\n\r\n");
        assert!(h.starts_with("HTTP/1.1 405"), "{h}");
    }

    #[test]
    fn the_embedded_wasm_exports_what_the_page_calls() {
        assert_eq!(&WASM[..4], b"\0asm");
        let js = APP_JS;
        for name in [
            "sl_new",
            "sl_set_seat",
            "sl_tick",
            "sl_step",
            "sl_reset",
            "sl_view",
            "sl_digest",
            "sl_load_policy",
            "sl_input_ptr",
            "sl_bench",
        ] {
            assert!(js.contains(name), "app.js calls {name}");
            assert!(
                WASM.windows(name.len()).any(|w| w == name.as_bytes()),
                "the wasm exports {name}"
            );
        }
    }
}
