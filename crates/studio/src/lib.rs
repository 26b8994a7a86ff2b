//! relievo studio: a local web page to tweak a graph live, see its outputs and place relief
//! cues.
//!
//! [`serve`] runs the watcher ([`relievo_watch::watch`]) on one thread and a small HTTP/1.1
//! server (`http`: [`httparse`] for the request heads, a thread per connection) bound to
//! 127.0.0.1 on another. The page is compiled into the binary (three.js
//! vendored, no network needed). Every request needs the random token of the printed URL (as a
//! query parameter, the `X-Relievo-Token` header, or the cookie the page sets); POSTs need the
//! header. A request whose URL holds `..` (plain or percent-encoded) is refused, and the only
//! files served are the output files the graph's nodes declare; the only files written are the
//! graph file and the cue files of its `relief.inflate` nodes, inside the graph's folder.
//!
//! Edits go through the graph file: [`edit::set_param`] rewrites one value in place (comments
//! and layout kept), the new text is validated like `relievo check` before it is written
//! atomically, and the watcher re-runs what is stale. The page hears node states, progress and
//! finished passes as server-sent events.

mod assets;
pub mod cues;
pub mod edit;
pub mod http;
mod server;

pub use server::{StudioOptions, serve};
