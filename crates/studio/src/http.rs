//! The studio's HTTP/1.1 transport: one thread per connection, one request per connection.
//!
//! Request heads are parsed by [`httparse`]; everything else here is plumbing. Why not a
//! server crate's pool: the studio keeps one connection open for ever (the event stream) beside
//! bursts of short ones (a page load asks for a dozen files at once). tiny_http 0.12 loses a
//! wake-up in its connection pool when two connections arrive back to back, and a connection
//! queued behind the event stream then waits for ever (seen here as images that never load on a
//! loaded machine). A thread per connection cannot starve that way, and on 127.0.0.1 for one
//! user the threads are few. Every reply closes its connection (`Connection: close`), so no
//! idle keep-alive connection holds a thread either.

use std::fs::File;
use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Largest request head (request line and headers) accepted.
const MAX_HEAD: usize = 64 << 10;
/// A client that sends nothing for this long is dropped.
const IO_TIMEOUT: Duration = Duration::from_secs(30);

/// The methods the studio answers; anything else is kept by name for the 404/405 reply.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Method {
    Get,
    Post,
    Other(String),
}

/// A parsed request: its line, its headers and the connection to answer on.
pub struct Request {
    method: Method,
    url: String,
    headers: Vec<(String, String)>,
    /// Body bytes that arrived with the head.
    early_body: Vec<u8>,
    stream: TcpStream,
}

/// Why a request body could not be read.
#[derive(Debug)]
pub enum BodyError {
    /// The socket failed or the client stopped sending.
    Io,
    /// Longer than the limit given.
    TooLarge,
    /// A body without `Content-Length` (chunked): not accepted.
    NoLength,
}

impl Request {
    /// The request target as sent (path and query).
    #[must_use]
    pub fn url(&self) -> &str {
        &self.url
    }

    #[must_use]
    pub fn method(&self) -> &Method {
        &self.method
    }

    /// The first header of that name (ASCII case-insensitive).
    #[must_use]
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    /// Reads the body (by its `Content-Length`), refusing more than `max` bytes.
    ///
    /// # Errors
    /// See [`BodyError`].
    pub fn read_body(&mut self, max: u64) -> Result<Vec<u8>, BodyError> {
        let len = match self.header("Content-Length") {
            Some(v) => v.trim().parse::<u64>().map_err(|_| BodyError::NoLength)?,
            None if self.header("Transfer-Encoding").is_some() => {
                return Err(BodyError::NoLength);
            }
            None => 0,
        };
        if len > max {
            return Err(BodyError::TooLarge);
        }
        let len = usize::try_from(len).map_err(|_| BodyError::TooLarge)?;
        let mut body = std::mem::take(&mut self.early_body);
        body.truncate(len);
        if body.len() < len {
            let mut rest = vec![0; len - body.len()];
            self.stream
                .read_exact(&mut rest)
                .map_err(|_| BodyError::Io)?;
            body.extend_from_slice(&rest);
        }
        Ok(body)
    }

    /// Writes the reply and closes the connection.
    ///
    /// # Errors
    /// When the client went away.
    pub fn respond(mut self, reply: Response) -> io::Result<()> {
        let mut head = format!("HTTP/1.1 {} {}\r\n", reply.status, reason(reply.status));
        for (k, v) in &reply.headers {
            head.push_str(&format!("{k}: {v}\r\n"));
        }
        let len = match &reply.body {
            Body::Bytes(b) => b.len() as u64,
            Body::File(_, n) => *n,
        };
        head.push_str(&format!(
            "Content-Length: {len}\r\nConnection: close\r\n\r\n"
        ));
        self.stream.write_all(head.as_bytes())?;
        if self.method != Method::Other("HEAD".into()) {
            match reply.body {
                Body::Bytes(b) => self.stream.write_all(&b)?,
                Body::File(f, n) => {
                    io::copy(&mut f.take(n), &mut self.stream)?;
                }
            }
        }
        self.stream.flush()?;
        let _ = self.stream.shutdown(Shutdown::Write);
        let _ = self.stream.set_read_timeout(Some(Duration::from_secs(2)));
        // Let the client read the reply before the socket closes (a close with unread
        // request bytes would reset the connection).
        let _ = io::copy(&mut (&self.stream).take(MAX_HEAD as u64), &mut io::sink());
        Ok(())
    }

    /// The raw connection, for a reply written piece by piece (the event stream). The caller
    /// writes the status line and headers itself.
    #[must_use]
    pub fn into_writer(self) -> TcpStream {
        let _ = self.stream.set_read_timeout(None);
        self.stream
    }
}

enum Body {
    Bytes(Vec<u8>),
    File(File, u64),
}

/// A reply: status, headers, body.
pub struct Response {
    status: u16,
    headers: Vec<(String, String)>,
    body: Body,
}

impl Response {
    #[must_use]
    pub fn from_data(bytes: Vec<u8>) -> Self {
        Response {
            status: 200,
            headers: Vec::new(),
            body: Body::Bytes(bytes),
        }
    }

    #[must_use]
    pub fn from_string(s: impl Into<String>) -> Self {
        Response::from_data(s.into().into_bytes())
    }

    /// A file's bytes, streamed (its length read now).
    ///
    /// # Errors
    /// When its metadata cannot be read.
    pub fn from_file(f: File) -> io::Result<Self> {
        let n = f.metadata()?.len();
        Ok(Response {
            status: 200,
            headers: Vec::new(),
            body: Body::File(f, n),
        })
    }

    #[must_use]
    pub fn with_status_code(mut self, status: u16) -> Self {
        self.status = status;
        self
    }

    /// Adds a header. Names and values must be plain ASCII without line breaks (the studio's
    /// are all constants or hex); anything else is dropped rather than split into two headers.
    #[must_use]
    pub fn with_header(mut self, (k, v): (String, String)) -> Self {
        let ok = |s: &str| s.bytes().all(|b| (b' '..=b'~').contains(&b));
        if ok(&k) && ok(&v) && !k.contains(':') {
            self.headers.push((k, v));
        }
        self
    }

    #[must_use]
    pub fn status(&self) -> u16 {
        self.status
    }
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        409 => "Conflict",
        411 => "Length Required",
        413 => "Payload Too Large",
        431 => "Request Header Fields Too Large",
        500 => "Internal Server Error",
        _ => "Status",
    }
}

/// A listening socket and the flag that stops its accept loop.
pub struct Server {
    listener: TcpListener,
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
}

impl Server {
    /// Binds the address.
    ///
    /// # Errors
    /// When the port is taken or not allowed.
    pub fn bind(addr: (&str, u16)) -> io::Result<Self> {
        let listener = TcpListener::bind(addr)?;
        let addr = listener.local_addr()?;
        Ok(Server {
            listener,
            addr,
            stop: Arc::new(AtomicBool::new(false)),
        })
    }

    #[must_use]
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Makes [`Server::serve`] return (from any thread).
    pub fn unblock(&self) {
        self.stop.store(true, Ordering::SeqCst);
        // Wake the blocking accept with a connection of our own.
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_secs(1));
    }

    /// Accepts connections until [`Server::unblock`], parsing each one's request on a scoped
    /// thread of its own and passing it to `handle` there. A connection whose head is not a
    /// valid request gets a 400 (431 when too long) and is closed.
    pub fn serve<'scope, 'env, F>(
        &'env self,
        s: &'scope std::thread::Scope<'scope, 'env>,
        handle: F,
    ) where
        F: Fn(Request) + Send + Sync + Copy + 'scope,
    {
        for conn in self.listener.incoming() {
            if self.stop.load(Ordering::SeqCst) {
                break;
            }
            let Ok(stream) = conn else { continue };
            s.spawn(move || {
                if let Some(req) = read_request(stream) {
                    handle(req);
                }
            });
        }
    }
}

/// Reads and parses one request head; answers and drops a bad one.
fn read_request(mut stream: TcpStream) -> Option<Request> {
    let _ = stream.set_read_timeout(Some(IO_TIMEOUT));
    let _ = stream.set_write_timeout(Some(IO_TIMEOUT));
    let _ = stream.set_nodelay(true);
    let mut buf = Vec::with_capacity(4096);
    let mut chunk = [0u8; 4096];
    loop {
        let n = stream.read(&mut chunk).ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
        let mut headers = [httparse::EMPTY_HEADER; 64];
        let mut parsed = httparse::Request::new(&mut headers);
        match parsed.parse(&buf) {
            Ok(httparse::Status::Complete(head_len)) => {
                let method = match parsed.method.unwrap_or("") {
                    "GET" => Method::Get,
                    "POST" => Method::Post,
                    m => Method::Other(m.to_string()),
                };
                let url = parsed.path.unwrap_or("/").to_string();
                let headers = parsed
                    .headers
                    .iter()
                    .map(|h| {
                        (
                            h.name.to_string(),
                            String::from_utf8_lossy(h.value).into_owned(),
                        )
                    })
                    .collect();
                return Some(Request {
                    method,
                    url,
                    headers,
                    early_body: buf[head_len..].to_vec(),
                    stream,
                });
            }
            Ok(httparse::Status::Partial) if buf.len() <= MAX_HEAD => {}
            Ok(httparse::Status::Partial) | Err(httparse::Error::TooManyHeaders) => {
                bad(stream, 431, "431: request head too large\n");
                return None;
            }
            Err(_) => {
                bad(stream, 400, "400: not an HTTP request\n");
                return None;
            }
        }
    }
}

fn bad(stream: TcpStream, status: u16, msg: &str) {
    let req = Request {
        method: Method::Get,
        url: String::new(),
        headers: Vec::new(),
        early_body: Vec::new(),
        stream,
    };
    let _ = req.respond(
        Response::from_string(msg)
            .with_status_code(status)
            .with_header(("Content-Type".into(), "text/plain; charset=utf-8".into())),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::BufRead;

    /// Starts a server answering each request with its method, URL, a header and its body,
    /// and returns its address; the server thread lives until the test process ends.
    fn echo_server() -> SocketAddr {
        let server: &'static Server = Box::leak(Box::new(Server::bind(("127.0.0.1", 0)).unwrap()));
        std::thread::spawn(move || {
            std::thread::scope(|s| {
                server.serve(s, |mut req: Request| {
                    let body = match req.read_body(16) {
                        Ok(b) => String::from_utf8_lossy(&b).into_owned(),
                        Err(e) => format!("{e:?}"),
                    };
                    let text = format!(
                        "{:?} {} {} {body}",
                        req.method(),
                        req.url(),
                        req.header("x-probe").unwrap_or("-")
                    );
                    let _ = req.respond(Response::from_string(text));
                });
            });
        });
        server.local_addr()
    }

    fn ask(addr: SocketAddr, raw: &[u8]) -> (String, String) {
        let mut s = TcpStream::connect(addr).unwrap();
        s.write_all(raw).unwrap();
        let mut r = io::BufReader::new(s);
        let mut status = String::new();
        r.read_line(&mut status).unwrap();
        let mut rest = String::new();
        r.read_to_string(&mut rest).unwrap();
        let body = rest.split("\r\n\r\n").nth(1).unwrap_or("").to_string();
        (status.trim().to_string(), body)
    }

    #[test]
    fn parses_method_url_headers_and_a_body_split_across_packets() {
        let addr = echo_server();
        let (st, body) = ask(
            addr,
            b"POST /api/x?y=1 HTTP/1.1\r\nHost: h\r\nX-Probe: yes\r\nContent-Length: 5\r\n\r\nhello",
        );
        assert_eq!(st, "HTTP/1.1 200 OK");
        assert_eq!(body, "Post /api/x?y=1 yes hello");
        // The body arriving after the head, in another write.
        let mut s = TcpStream::connect(addr).unwrap();
        s.write_all(b"POST /b HTTP/1.1\r\nContent-Length: 3\r\n\r\n")
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
        s.write_all(b"abc").unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).unwrap();
        assert!(out.ends_with("Post /b - abc"), "{out}");
        assert!(out.contains("Connection: close"), "{out}");
    }

    #[test]
    fn refuses_oversized_bodies_and_garbage() {
        let addr = echo_server();
        let (_, body) = ask(
            addr,
            b"POST / HTTP/1.1\r\nContent-Length: 99\r\n\r\n0123456789",
        );
        assert!(body.ends_with("TooLarge"), "{body}");
        let (st, _) = ask(addr, b"\x00\x01 nonsense\r\n\r\n");
        assert!(st.starts_with("HTTP/1.1 400"), "{st}");
        let mut huge = b"GET / HTTP/1.1\r\nX-Pad: ".to_vec();
        huge.extend(std::iter::repeat_n(b'a', MAX_HEAD + 10));
        let (st, _) = ask(addr, &huge);
        assert!(st.starts_with("HTTP/1.1 431"), "{st}");
    }

    #[test]
    fn a_held_connection_does_not_delay_a_burst_of_others() {
        // The event stream's case: one connection never answered, then many at once.
        let server: &'static Server = Box::leak(Box::new(Server::bind(("127.0.0.1", 0)).unwrap()));
        std::thread::spawn(move || {
            std::thread::scope(|s| {
                server.serve(s, |req: Request| {
                    if req.url() == "/hold" {
                        let _w = req.into_writer();
                        std::thread::sleep(Duration::from_secs(3600));
                    } else {
                        let _ = req.respond(Response::from_string("ok"));
                    }
                });
            });
        });
        let addr = server.local_addr();
        let mut hold = TcpStream::connect(addr).unwrap();
        hold.write_all(b"GET /hold HTTP/1.1\r\n\r\n").unwrap();
        let askers: Vec<_> = (0..24)
            .map(|_| std::thread::spawn(move || ask(addr, b"GET /x HTTP/1.1\r\n\r\n").1))
            .collect();
        for a in askers {
            assert_eq!(a.join().unwrap(), "ok");
        }
    }
}
