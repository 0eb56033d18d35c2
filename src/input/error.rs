//! The errors of study files: which file, which key, which line, and a message that says
//! what is allowed and the fix.

/// What is wrong in an input file, before the file is named: the key at fault (when one
/// is), its line (when known) and the whole message, which names the key itself.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct KeyError {
    /// The dotted key path: `metrics.band`, `robot.set.hexa.h_mm`, `sampler.axis`.
    pub key: Option<String>,
    /// 1-based line of the key in the file.
    pub line: Option<usize>,
    pub message: String,
}

impl KeyError {
    /// An error of `key`; `message` names it.
    pub fn at(key: impl Into<String>, message: impl Into<String>) -> Self {
        KeyError {
            key: Some(key.into()),
            line: None,
            message: message.into(),
        }
    }

    /// An error of the file as a whole (its syntax, a value serde refused).
    pub fn whole_file(message: impl Into<String>) -> Self {
        KeyError {
            key: None,
            line: None,
            message: message.into(),
        }
    }

    /// The same error, located on `line`.
    pub fn on_line(self, line: Option<usize>) -> Self {
        KeyError { line, ..self }
    }
}

/// A study file (map or dynamics) that cannot be used: "FILE: MESSAGE", the message
/// naming the key and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {message}")]
pub struct StudyError {
    pub file: String,
    pub key: Option<String>,
    pub line: Option<usize>,
    pub message: String,
}

impl StudyError {
    /// `error` in the file `file`.
    pub fn new(file: &str, error: KeyError) -> Self {
        StudyError {
            file: file.to_string(),
            key: error.key,
            line: error.line,
            message: error.message,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_study_error_shows_the_file_then_the_message_and_keeps_the_place() {
        let error = StudyError::new(
            "s.toml",
            KeyError::at(
                "metrics.band",
                "`metrics.band` = [2, 1]: needs 0 < low < high",
            )
            .on_line(Some(7)),
        );
        assert_eq!(
            error.to_string(),
            "s.toml: `metrics.band` = [2, 1]: needs 0 < low < high"
        );
        assert_eq!(
            (error.key.as_deref(), error.line),
            (Some("metrics.band"), Some(7))
        );
        let error = StudyError::new("s.toml", KeyError::whole_file("not TOML"));
        assert_eq!((error.key, error.line), (None, None));
    }
}
