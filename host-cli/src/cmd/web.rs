//! `soccerlab pen web`: Pen Football in the browser against a trained agent (library:
//! [`crate::pen::web`]).

use crate::pen::web;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// `pen web`'s arguments.
#[derive(Args, Clone, Debug)]
pub struct WebArgs {
    /// The agent the page plays with: a .slpol policy file or a `pen train` run folder
    /// (its policy.slpol); default: the shipped agent (web/agents/pen-64x64.slpol).
    #[arg(long)]
    agent: Option<PathBuf>,
    /// Write the page into this folder (index.html, app.js, soccerlab_web.wasm,
    /// agent.slpol); an existing folder is refused unless --force.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the page in an existing --out.
    #[arg(long)]
    force: bool,
    /// Serve the page on http://127.0.0.1:PORT/ until stopped.
    #[arg(long)]
    serve: bool,
    /// The port to serve on (0: any free port; the address is printed).
    #[arg(long, default_value_t = 8000)]
    port: u16,
    /// Instead: replay a game record saved from the page (`soccerlab.gameLog()` as JSON) on
    /// the native core with the same agents (--agent) and compare the digests.
    #[arg(long, conflicts_with_all = ["out", "serve"])]
    verify: Option<PathBuf>,
}

/// Runs `pen web`.
pub fn run(a: WebArgs) -> Result<()> {
    web::run(&web::Args {
        agent: a.agent,
        out: a.out,
        force: a.force,
        serve: a.serve,
        port: a.port,
        verify: a.verify,
    })
}
