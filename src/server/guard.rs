//! Who may reach the arm from a browser: the `Host` of every request and the `Origin` of every
//! WebSocket upgrade and state-changing request, checked before routing (docs/security.md).
//!
//! ```text
//! Host   (DNS rebinding)   name ∈ served names, port = bound port (or absent)    else 421, field "Host"
//! Origin (cross-site)      absent, or scheme://Host (http/https), or allow-listed else 403, field "Origin"
//! ```
//!
//! Served names: the bound address itself; `localhost`, `127.0.0.1` and `[::1]` when the bound
//! address is loopback or a wildcard; every `--allow-host` entry (`NAME` matches any port,
//! `NAME:PORT` that port only). A wildcard bind (`0.0.0.0`, `[::]`) with no `--allow-host`
//! accepts every name: the server cannot know the names it is reached by, and the token, which
//! such a bind requires, is then the defence. A request without `Host` (HTTP/1.0 probes such as
//! the Docker health check) passes: no browser sends one.
//!
//! Origin is checked on upgrades and on every method that is not safe (RFC 9110 §9.2.1: all but
//! GET, HEAD, OPTIONS, TRACE). Browsers send it on all of those, so "absent" means a script or
//! curl, which the Host check and the token govern. A page's own origin is the server's when its
//! authority is the request's (already checked) `Host`: the viewer, served here, passes.

use std::net::SocketAddr;
use std::str::FromStr;
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderMap, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;

/// A host name the server answers to besides its own, from `--allow-host NAME[:PORT]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AllowedHost {
    /// Lower-case name (`[…]` around an IPv6 address).
    name: String,
    /// The port it must come with; `None` = any port.
    port: Option<u16>,
}

impl FromStr for AllowedHost {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (name, port) = split_authority(s.trim()).ok_or_else(|| {
            format!("{s:?} is not a host name, NAME or NAME:PORT (an IPv6 address in [])")
        })?;
        Ok(Self { name, port })
    }
}

/// A web origin allowed to send upgrades and state-changing requests, from
/// `--allow-origin scheme://host[:port]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AllowedOrigin(Origin);

impl FromStr for AllowedOrigin {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        // A trailing slash is how origins are often pasted from an address bar.
        let t = s.trim();
        let t = t.strip_suffix('/').unwrap_or(t);
        Origin::parse(t).map(Self).ok_or_else(|| {
            format!("{s:?} is not an origin: scheme://host[:port], no path (e.g. https://console.example:8443)")
        })
    }
}

/// A serialised origin, normalised: lower case, the scheme's default port dropped.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Origin {
    scheme: String,
    host: String,
    port: Option<u16>,
}

fn default_port(scheme: &str) -> Option<u16> {
    match scheme {
        "http" | "ws" => Some(80),
        "https" | "wss" => Some(443),
        _ => None,
    }
}

impl Origin {
    fn parse(s: &str) -> Option<Self> {
        let (scheme, rest) = s.split_once("://")?;
        let mut chars = scheme.chars();
        let scheme_ok = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
            && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'));
        if !scheme_ok {
            return None;
        }
        let scheme = scheme.to_ascii_lowercase();
        let (host, port) = split_authority(rest)?;
        let port = port.filter(|p| Some(*p) != default_port(&scheme));
        Some(Self { scheme, host, port })
    }
}

/// `host[:port]` → (lower-case host, port). `None` for anything that is not a plain authority
/// (userinfo, path, an unbracketed IPv6 address, a port that is not a u16).
fn split_authority(s: &str) -> Option<(String, Option<u16>)> {
    let (host, port) = if let Some(rest) = s.strip_prefix('[') {
        let (inner, after) = rest.split_once(']')?;
        if inner.is_empty()
            || !inner
                .chars()
                .all(|c| c.is_ascii_hexdigit() || c == ':' || c == '.')
        {
            return None;
        }
        (
            &s[..inner.len() + 2],
            after
                .strip_prefix(':')
                .or(Some(after).filter(|a| a.is_empty()))?,
        )
    } else {
        match s.split_once(':') {
            Some((h, p)) => (h, p),
            None => (s, ""),
        }
    };
    let name_ok = host.starts_with('[')
        || (!host.is_empty()
            && host
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '.' | '_' | '~')));
    if !name_ok {
        return None;
    }
    // An empty port ("localhost:") is allowed by RFC 3986 and means the default.
    let port = if port.is_empty() {
        None
    } else if port.chars().all(|c| c.is_ascii_digit()) {
        Some(port.parse::<u16>().ok()?)
    } else {
        return None;
    };
    Some((host.to_ascii_lowercase(), port))
}

/// Whether a request asks to upgrade to a WebSocket (`Upgrade: websocket`, any case).
pub fn is_websocket_upgrade(headers: &HeaderMap) -> bool {
    headers
        .get_all(header::UPGRADE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim().eq_ignore_ascii_case("websocket"))
}

/// The Host and Origin rules of one listening address.
#[derive(Debug, Clone)]
pub struct Guard {
    /// Names accepted with the bound port (or none).
    own_names: Vec<String>,
    /// The bound port.
    port: u16,
    /// `--allow-host` entries.
    hosts: Vec<AllowedHost>,
    /// Every Host accepted (a wildcard bind without `--allow-host`).
    any_host: bool,
    /// `--allow-origin` entries.
    origins: Vec<AllowedOrigin>,
}

impl Guard {
    /// The rules of a server bound to `local`.
    pub fn new(local: SocketAddr, hosts: &[AllowedHost], origins: &[AllowedOrigin]) -> Self {
        let ip = local.ip();
        let mut own_names = Vec::new();
        if ip.is_loopback() || ip.is_unspecified() {
            own_names.extend(["localhost", "127.0.0.1", "[::1]"].map(String::from));
        }
        if !ip.is_unspecified() {
            own_names.push(match ip {
                std::net::IpAddr::V4(v4) => v4.to_string(),
                std::net::IpAddr::V6(v6) => format!("[{v6}]"),
            });
        }
        Self {
            own_names,
            port: local.port(),
            hosts: hosts.to_vec(),
            any_host: ip.is_unspecified() && hosts.is_empty(),
            origins: origins.to_vec(),
        }
    }

    /// The request's `Host` (or, in HTTP/2, its URI's authority); `Ok(None)` when it has none.
    fn host_of(req: &Request) -> Result<Option<(String, Option<u16>)>, ApiError> {
        let refused = |m: &str| ApiError::Misdirected {
            message: m.to_string(),
            field: "Host".into(),
        };
        let mut values = req.headers().get_all(header::HOST).iter();
        let text = match (values.next(), values.next()) {
            (Some(_), Some(_)) => return Err(refused("more than one Host header")),
            (Some(v), None) => v
                .to_str()
                .map_err(|_| refused("the Host header is not ASCII"))?
                .to_string(),
            (None, _) => match req.uri().authority() {
                Some(a) => a.as_str().to_string(),
                None => return Ok(None),
            },
        };
        split_authority(&text)
            .map(Some)
            .ok_or_else(|| refused("the Host header is not host[:port]"))
    }

    /// 421 unless the request's Host is one this server answers to.
    pub fn check_host(&self, req: &Request) -> Result<(), ApiError> {
        if self.any_host {
            return Ok(());
        }
        let Some((name, port)) = Self::host_of(req)? else {
            return Ok(());
        };
        let own = self.own_names.contains(&name) && port.is_none_or(|p| p == self.port);
        let listed = self
            .hosts
            .iter()
            .any(|h| h.name == name && h.port.is_none_or(|hp| port.unwrap_or(80) == hp));
        if own || listed {
            Ok(())
        } else {
            Err(ApiError::Misdirected {
                message: format!(
                    "this server does not answer to host {name:?} (allow it with --allow-host)"
                ),
                field: "Host".into(),
            })
        }
    }

    /// 403 unless the request's Origin (if any) is the server's own or allow-listed. Only
    /// upgrades and unsafe methods are checked.
    pub fn check_origin(&self, req: &Request) -> Result<(), ApiError> {
        if req.method().is_safe() && !is_websocket_upgrade(req.headers()) {
            return Ok(());
        }
        let refused = |m: String| ApiError::Forbidden {
            message: m,
            field: "Origin".into(),
        };
        let mut values = req.headers().get_all(header::ORIGIN).iter();
        let text = match (values.next(), values.next()) {
            (None, _) => return Ok(()),
            (Some(_), Some(_)) => return Err(refused("more than one Origin header".into())),
            (Some(v), None) => v
                .to_str()
                .map_err(|_| refused("the Origin header is not ASCII".into()))?,
        };
        let Some(origin) = Origin::parse(text) else {
            return Err(refused(format!(
                "origin {text:?} may not drive this server (an opaque or malformed origin)"
            )));
        };
        if self.origins.iter().any(|a| a.0 == origin) {
            return Ok(());
        }
        let own = matches!(origin.scheme.as_str(), "http" | "https")
            && Self::host_of(req)
                .ok()
                .flatten()
                .is_some_and(|(name, port)| {
                    let port = port.filter(|p| Some(*p) != default_port(&origin.scheme));
                    name == origin.host && port == origin.port
                });
        if own {
            Ok(())
        } else {
            Err(refused(format!(
                "origin {text:?} may not drive this server (allow it with --allow-origin)"
            )))
        }
    }
}

/// Middleware: the Host rule on every request, the Origin rule where it applies.
pub async fn check(State(guard): State<Arc<Guard>>, req: Request, next: Next) -> Response {
    if let Err(e) = guard
        .check_host(&req)
        .and_then(|()| guard.check_origin(&req))
    {
        tracing::info!(field = ?e.body().error.field, message = %e, "request refused");
        return e.into_response();
    }
    next.run(req).await
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::body::Body;

    fn req(method: &str, host: Option<&str>, origin: Option<&str>) -> Request {
        let mut b = Request::builder().method(method).uri("/api/v1/sessions");
        if let Some(h) = host {
            b = b.header(header::HOST, h);
        }
        if let Some(o) = origin {
            b = b.header(header::ORIGIN, o);
        }
        b.body(Body::empty()).unwrap()
    }

    fn loopback() -> Guard {
        Guard::new("127.0.0.1:8080".parse().unwrap(), &[], &[])
    }

    #[test]
    fn authorities_parse_or_are_refused_without_panic() {
        assert_eq!(
            split_authority("LocalHost:8080"),
            Some(("localhost".into(), Some(8080)))
        );
        assert_eq!(
            split_authority("[::1]:80"),
            Some(("[::1]".into(), Some(80)))
        );
        assert_eq!(split_authority("[::1]"), Some(("[::1]".into(), None)));
        assert_eq!(split_authority("a:"), Some(("a".into(), None)));
        for bad in [
            "", ":80", "a:b", "a:99999", "::1", "[::1", "[x]:1", "[::1]x", "u@h", "h/p", "h:1:2",
            "é",
        ] {
            assert_eq!(split_authority(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn host_rules() {
        let g = loopback();
        for ok in [
            "127.0.0.1:8080",
            "localhost:8080",
            "[::1]:8080",
            "LOCALHOST",
            "localhost:",
        ] {
            assert!(g.check_host(&req("GET", Some(ok), None)).is_ok(), "{ok}");
        }
        assert!(g.check_host(&req("GET", None, None)).is_ok());
        for bad in [
            "evil.example:8080",
            "localhost:8081",
            "127.0.0.1:80",
            "0.0.0.0:8080",
            "x y",
        ] {
            let e = g.check_host(&req("GET", Some(bad), None)).unwrap_err();
            assert_eq!(e.status().as_u16(), 421, "{bad}");
            assert_eq!(e.body().error.field.as_deref(), Some("Host"));
        }
        // A wildcard bind accepts any name until an allow-list is given.
        let any = Guard::new("0.0.0.0:8080".parse().unwrap(), &[], &[]);
        assert!(
            any.check_host(&req("GET", Some("evil.example"), None))
                .is_ok()
        );
        let listed = Guard::new(
            "0.0.0.0:8080".parse().unwrap(),
            &[
                "arm.example".parse().unwrap(),
                "tunnel:9000".parse().unwrap(),
            ],
            &[],
        );
        for ok in [
            "arm.example",
            "arm.example:443",
            "tunnel:9000",
            "localhost:8080",
        ] {
            assert!(
                listed.check_host(&req("GET", Some(ok), None)).is_ok(),
                "{ok}"
            );
        }
        for bad in ["evil.example:8080", "tunnel:9001", "tunnel"] {
            assert!(
                listed.check_host(&req("GET", Some(bad), None)).is_err(),
                "{bad}"
            );
        }
    }

    #[test]
    fn origin_rules() {
        let g = Guard::new(
            "127.0.0.1:8080".parse().unwrap(),
            &[],
            &["HTTPS://Console.Example:443/".parse().unwrap()],
        );
        let h = Some("127.0.0.1:8080");
        for ok in [
            None,
            Some("http://127.0.0.1:8080"),
            Some("https://console.example"),
        ] {
            assert!(g.check_origin(&req("PUT", h, ok)).is_ok(), "{ok:?}");
        }
        for bad in [
            "http://evil.example",
            "http://localhost:8080", // not the authority the page was served under
            "http://127.0.0.1:8081",
            "null",
            "ftp://127.0.0.1:8080",
            "https://console.example:8443",
        ] {
            let e = g.check_origin(&req("DELETE", h, Some(bad))).unwrap_err();
            assert_eq!(e.status().as_u16(), 403, "{bad}");
            assert_eq!(e.body().error.field.as_deref(), Some("Origin"));
        }
        // Safe methods are not checked; upgrades are.
        assert!(
            g.check_origin(&req("GET", h, Some("http://evil.example")))
                .is_ok()
        );
        let mut up = req("GET", h, Some("http://evil.example"));
        up.headers_mut()
            .insert(header::UPGRADE, "WebSocket".parse().unwrap());
        assert!(g.check_origin(&up).is_err());
    }

    #[test]
    fn allow_list_entries_are_validated() {
        assert!("https://a.example/path".parse::<AllowedOrigin>().is_err());
        assert!("a.example".parse::<AllowedOrigin>().is_err());
        assert!("https://a.example:99999".parse::<AllowedOrigin>().is_err());
        assert!("http://a.example/".parse::<AllowedOrigin>().is_ok());
        assert!("a b".parse::<AllowedHost>().is_err());
        assert!("[::1]:8080".parse::<AllowedHost>().is_ok());
    }
}
