//! Operator authentication. The dashboard is read-only unless the monitor was started with an
//! operator token (`--operator-token-file FILE` or `HANDSYNC_MONITOR_TOKEN`); commands then
//! need `Authorization: Bearer <token>`. No cookies, so another site cannot forge a command.

use crate::error::{MonitorError, MonitorResult};
use std::path::Path;

/// Shortest token accepted.
pub const MIN_TOKEN_LEN: usize = 8;

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// No token configured: the monitor is read-only.
    ReadOnly,
    /// No `Authorization: Bearer` header.
    Missing,
    /// Wrong token.
    Wrong,
}

/// The operator token, if commands are enabled.
#[derive(Clone, Default)]
pub struct OperatorAuth {
    token: Option<String>,
}

impl std::fmt::Debug for OperatorAuth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OperatorAuth")
            .field("enabled", &self.token.is_some())
            .finish()
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = a.len() ^ b.len();
    for i in 0..a.len().max(b.len()) {
        let x = a.get(i).copied().unwrap_or(0);
        let y = b.get(i).copied().unwrap_or(0xff);
        diff |= usize::from(x ^ y);
    }
    diff == 0
}

impl OperatorAuth {
    /// Read-only: every command is refused.
    pub fn read_only() -> Self {
        Self { token: None }
    }

    /// Commands allowed with `token` (surrounding whitespace trimmed; at least
    /// [`MIN_TOKEN_LEN`] characters).
    pub fn with_token(token: &str) -> MonitorResult<Self> {
        let t = token.trim();
        if t.len() < MIN_TOKEN_LEN {
            return Err(MonitorError::Token(format!(
                "the operator token must have at least {MIN_TOKEN_LEN} characters"
            )));
        }
        if t.chars().any(char::is_control) {
            return Err(MonitorError::Token(
                "the operator token has control characters".into(),
            ));
        }
        Ok(Self {
            token: Some(t.to_string()),
        })
    }

    /// From a file (first line) or a value (e.g. the environment); the file wins; neither →
    /// read-only.
    pub fn load(file: Option<&Path>, value: Option<&str>) -> MonitorResult<Self> {
        if let Some(p) = file {
            let text = std::fs::read_to_string(p)
                .map_err(|e| MonitorError::Token(format!("reading {}: {e}", p.display())))?;
            return Self::with_token(text.lines().next().unwrap_or(""));
        }
        match value {
            Some(v) if !v.trim().is_empty() => Self::with_token(v),
            _ => Ok(Self::read_only()),
        }
    }

    /// Whether commands are enabled at all.
    pub fn enabled(&self) -> bool {
        self.token.is_some()
    }

    /// Checks an `Authorization` header value.
    pub fn check(&self, authorization: Option<&str>) -> Result<(), Refusal> {
        let Some(token) = &self.token else {
            return Err(Refusal::ReadOnly);
        };
        let Some(given) = authorization.and_then(|h| h.trim().strip_prefix("Bearer ")) else {
            return Err(Refusal::Missing);
        };
        if constant_time_eq(given.trim().as_bytes(), token.as_bytes()) {
            Ok(())
        } else {
            Err(Refusal::Wrong)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_only_refuses_everything() {
        let a = OperatorAuth::read_only();
        assert!(!a.enabled());
        assert_eq!(a.check(Some("Bearer anything")), Err(Refusal::ReadOnly));
        assert_eq!(
            OperatorAuth::load(None, Some("  ")).unwrap().check(None),
            Err(Refusal::ReadOnly)
        );
    }

    #[test]
    fn token_checks() {
        let a = OperatorAuth::with_token(" s3cret-token\n").unwrap();
        assert!(a.enabled());
        assert_eq!(a.check(Some("Bearer s3cret-token")), Ok(()));
        assert_eq!(a.check(Some("Bearer s3cret-tokex")), Err(Refusal::Wrong));
        assert_eq!(a.check(Some("Bearer s3cret")), Err(Refusal::Wrong));
        assert_eq!(
            a.check(Some("Bearer s3cret-token-longer")),
            Err(Refusal::Wrong)
        );
        assert_eq!(a.check(Some("Basic s3cret-token")), Err(Refusal::Missing));
        assert_eq!(a.check(None), Err(Refusal::Missing));
        assert!(!format!("{a:?}").contains("s3cret"), "never logged");
    }

    #[test]
    fn short_tokens_and_missing_files_are_errors() {
        assert!(OperatorAuth::with_token("short").is_err());
        let e = OperatorAuth::load(Some(Path::new("/nonexistent/token")), None).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/token"));
        let dir = std::env::temp_dir().join(format!("monitor-token-{}", std::process::id()));
        std::fs::write(&dir, "from-the-file\nignored\n").unwrap();
        let a = OperatorAuth::load(Some(&dir), Some("from-the-env")).unwrap();
        assert_eq!(a.check(Some("Bearer from-the-file")), Ok(()));
        let _ = std::fs::remove_file(dir);
    }
}
