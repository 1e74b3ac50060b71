//! The shared secret of live input: where it comes from, the first line that carries it, and
//! the constant-time comparison.
//!
//! A client of `--listen` with a token must open with `{"auth": "TOKEN"}` (JSON lines) or
//! `# auth TOKEN` (`.fap` text; a comment to any other `.fap` reader) as its first line. The
//! token travels in clear: across machines, put TLS in front (README, "Trust boundaries").

use std::net::SocketAddr;
use std::path::Path;

/// The environment variable a token may come from instead of `--token-file`.
pub const TOKEN_ENV: &str = "FAPLAY_TOKEN";

/// Fewest characters a token may have: 16 random base64 characters are 96 bits, beyond
/// guessing over a socket that admits one try per connection.
pub const MIN_TOKEN_LEN: usize = 16;

/// Longest token (and so the auth line's bound, with its framing).
pub const MAX_TOKEN_LEN: usize = 512;

/// A token that passed [`AuthToken::new`]: printable ASCII without spaces, so both line forms
/// carry it unquoted and unescaped.
#[derive(Clone, PartialEq, Eq)]
pub struct AuthToken(String);

impl std::fmt::Debug for AuthToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Never print the secret (it would land in logs).
        write!(f, "AuthToken(<{} characters>)", self.0.len())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum AuthError {
    #[error("--token-file {file}: cannot read: {source}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// `from` is `--token-file FILE` or the environment variable.
    #[error("{from}: {what}")]
    BadToken { from: String, what: String },
    #[error(
        "--listen {addr}: refusing to accept FAP input from other machines without a token: anyone who can reach the port could drive the face. Give --token-file FILE (or set FAPLAY_TOKEN), listen on 127.0.0.1, or pass --insecure on a network you trust"
    )]
    OpenToTheNetwork { addr: SocketAddr },
}

impl crate::exit::ExitCode for AuthError {
    fn exit_code(&self) -> i32 {
        match self {
            AuthError::Read { .. } | AuthError::BadToken { .. } => crate::exit::INPUT,
            AuthError::OpenToTheNetwork { .. } => crate::exit::USAGE,
        }
    }
}

impl AuthToken {
    /// `from` names where `text` came from, for messages.
    pub fn new(text: &str, from: &str) -> Result<AuthToken, AuthError> {
        let bad = |what: String| AuthError::BadToken {
            from: from.to_string(),
            what,
        };
        let t = text.trim();
        if t.len() < MIN_TOKEN_LEN {
            return Err(bad(format!(
                "the token has {} characters; use at least {MIN_TOKEN_LEN} random ones (e.g. `head -c 24 /dev/urandom | base64`)",
                t.len()
            )));
        }
        if t.len() > MAX_TOKEN_LEN {
            return Err(bad(format!(
                "the token is longer than {MAX_TOKEN_LEN} characters"
            )));
        }
        if !t.bytes().all(|b| b.is_ascii_graphic()) {
            return Err(bad(
                "the token must be printable ASCII without spaces".into()
            ));
        }
        if t.contains(['"', '\\']) {
            return Err(bad("the token must not contain '\"' or '\\'".into()));
        }
        Ok(AuthToken(t.to_string()))
    }

    /// The first line of `file` (surrounding whitespace dropped).
    pub fn from_file(file: &Path) -> Result<AuthToken, AuthError> {
        let name = file.display().to_string();
        let text = std::fs::read_to_string(file).map_err(|source| AuthError::Read {
            file: name.clone(),
            source,
        })?;
        AuthToken::new(
            text.lines().next().unwrap_or(""),
            &format!("--token-file {name}"),
        )
    }

    /// `--token-file` if given, else [`TOKEN_ENV`] if set, else none.
    pub fn from_file_or_env(file: Option<&Path>) -> Result<Option<AuthToken>, AuthError> {
        if let Some(f) = file {
            return AuthToken::from_file(f).map(Some);
        }
        match std::env::var(TOKEN_ENV) {
            Ok(v) => AuthToken::new(&v, TOKEN_ENV).map(Some),
            Err(_) => Ok(None),
        }
    }

    /// The `.fap` text form of the auth line, with its line end.
    pub fn fap_line(&self) -> String {
        format!("# auth {}\n", self.0)
    }

    /// The JSON-lines form of the auth line, with its line end.
    pub fn json_line(&self) -> String {
        format!("{{\"auth\": \"{}\"}}\n", self.0)
    }

    /// Is `offered` this token? Takes the same time wherever the first difference lies.
    pub fn matches(&self, offered: &[u8]) -> bool {
        constant_time_eq(self.0.as_bytes(), offered)
    }
}

/// Listening beyond loopback needs a token, or `insecure` said on purpose.
pub fn check_listen(
    addr: SocketAddr,
    token: Option<&AuthToken>,
    insecure: bool,
) -> Result<(), AuthError> {
    if token.is_none() && !insecure && !addr.ip().is_loopback() {
        return Err(AuthError::OpenToTheNetwork { addr });
    }
    Ok(())
}

/// Which form an auth line took (it also tells the protocol the client speaks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AuthForm {
    Json,
    FapText,
}

/// The token an auth line offers, and its form; `None` if `line` (without its line end) is
/// neither `{"auth": "TOKEN"}` nor `# auth TOKEN`.
pub fn parse_auth_line(line: &[u8]) -> Option<(AuthForm, String)> {
    let text = std::str::from_utf8(line).ok()?.trim();
    if let Some(rest) = text.strip_prefix('#') {
        let rest = rest.trim_start().strip_prefix("auth")?;
        // `# authX` is some other comment.
        if !rest.starts_with([' ', '\t']) {
            return None;
        }
        let token = rest.trim();
        return (!token.is_empty() && !token.contains(char::is_whitespace))
            .then(|| (AuthForm::FapText, token.to_string()));
    }
    if text.starts_with('{') {
        let value: serde_json::Value = serde_json::from_str(text).ok()?;
        let object = value.as_object()?;
        if object.len() != 1 {
            return None;
        }
        return Some((AuthForm::Json, object.get("auth")?.as_str()?.to_string()));
    }
    None
}

/// `a == b`, in time that depends on `a.len()` only (the secret's length, not its content or
/// where `b` first differs).
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = (a.len() != b.len()) as u8;
    for (i, &x) in a.iter().enumerate() {
        let y = b.get(i).copied().unwrap_or(0);
        // black_box keeps the optimiser from turning the fold into an early exit.
        diff |= std::hint::black_box(x ^ y);
    }
    std::hint::black_box(diff) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: &str = "0123456789abcdefXYZ";

    #[test]
    fn both_line_forms_parse() {
        let tok = AuthToken::new(T, "test").unwrap();
        let (f, t) = parse_auth_line(tok.json_line().trim_end().as_bytes()).unwrap();
        assert_eq!((f, t.as_str()), (AuthForm::Json, T));
        let (f, t) = parse_auth_line(tok.fap_line().trim_end().as_bytes()).unwrap();
        assert_eq!((f, t.as_str()), (AuthForm::FapText, T));
        assert!(parse_auth_line(br#"  {"auth":"abc"}  "#).is_some());
        assert!(parse_auth_line(b"#auth\tabc").is_some());
    }

    #[test]
    fn other_lines_are_not_auth_lines() {
        for l in [
            &b"# authabc"[..],
            b"# auth",
            b"# auth a b",
            b"# comment",
            br#"{"auth": 5}"#,
            br#"{"auth": "a", "t": 0}"#,
            br#"{"t": 0, "faps": {}}"#,
            b"2.1 name 25 10",
            b"\xff\xfe",
            b"",
        ] {
            assert!(
                parse_auth_line(l).is_none(),
                "{:?}",
                String::from_utf8_lossy(l)
            );
        }
    }

    #[test]
    fn a_json_escape_is_the_character_it_spells() {
        let tok = AuthToken::new(T, "test").unwrap();
        let line = format!(r#"{{"auth": "\u0030{}"}}"#, &T[1..]);
        let (_, t) = parse_auth_line(line.as_bytes()).unwrap();
        assert!(tok.matches(t.as_bytes()));
    }

    #[test]
    fn comparison_needs_every_byte_and_the_length() {
        let tok = AuthToken::new(T, "test").unwrap();
        assert!(tok.matches(T.as_bytes()));
        assert!(!tok.matches(&T.as_bytes()[..T.len() - 1]));
        assert!(!tok.matches(format!("{T}0").as_bytes()));
        assert!(!tok.matches(b""));
        let mut last = T.as_bytes().to_vec();
        *last.last_mut().unwrap() ^= 1;
        assert!(!tok.matches(&last));
    }

    #[test]
    fn weak_or_unframeable_tokens_are_refused() {
        assert!(AuthToken::new("short", "f").is_err());
        assert!(AuthToken::new("0123456789 abcdef", "f").is_err());
        assert!(AuthToken::new("0123456789\"abcdef", "f").is_err());
        assert!(AuthToken::new("0123456789abcdéf", "f").is_err());
        assert!(AuthToken::new(&"a".repeat(MAX_TOKEN_LEN + 1), "f").is_err());
        assert_eq!(
            AuthToken::new(&format!("  {T}\n"), "f").unwrap(),
            AuthToken::new(T, "f").unwrap()
        );
    }

    #[test]
    fn non_loopback_needs_a_token_or_insecure() {
        let open: SocketAddr = "0.0.0.0:5000".parse().unwrap();
        let local: SocketAddr = "127.0.0.1:5000".parse().unwrap();
        let v6: SocketAddr = "[::1]:5000".parse().unwrap();
        let tok = AuthToken::new(T, "f").unwrap();
        let e = check_listen(open, None, false).unwrap_err().to_string();
        assert!(
            e.contains("--token-file") && e.contains("--insecure"),
            "{e}"
        );
        assert!(check_listen(open, Some(&tok), false).is_ok());
        assert!(check_listen(open, None, true).is_ok());
        assert!(check_listen(local, None, false).is_ok());
        assert!(check_listen(v6, None, false).is_ok());
    }
}
