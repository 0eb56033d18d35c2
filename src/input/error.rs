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

    /// The same error with the line of its key in the TOML `text`, when it has none and
    /// the key is written there: `metrics.band` as `band = ...` under `[metrics]` (or as
    /// `metrics.band = ...` at the top level), `robot.set.hexa.h_m` as `hexa.h_m = ...`
    /// under `[robot.set]`.
    pub fn located_in(self, text: &str) -> Self {
        let (None, Some(key)) = (self.line, self.key.as_deref()) else {
            return self;
        };
        let parts: Vec<&str> = key.split('.').collect();
        // The deepest table first: `[output.csv]` before `[output]` for `output.csv.split`.
        let line = (0..parts.len()).rev().find_map(|i| {
            let header = match i {
                0 => String::new(),
                _ => format!("[{}]", parts[..i].join(".")),
            };
            line_of_key(text, &header, 0, &parts[i..].join("."))
        });
        KeyError { line, ..self }
    }
}

/// The 1-based line of `key = …` in the `nth` (0-based) table headed `header` (`""`:
/// the top level, before any table) of the TOML `text`.
pub(crate) fn line_of_key(text: &str, header: &str, nth: usize, key: &str) -> Option<usize> {
    let mut count = 0;
    let mut inside = header.is_empty();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.starts_with('[') {
            let this = line.split('#').next().unwrap_or_default().trim() == header;
            if this {
                count += 1;
            }
            inside = this && count == nth + 1;
        } else if inside
            && let Some((name, _)) = line.split_once('=')
            && name.trim().trim_matches('"') == key
        {
            return Some(i + 1);
        }
    }
    None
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

    #[test]
    fn a_key_is_found_under_its_table_or_written_in_full() {
        let text = "version = 2\n[robot]\nuse = \"paper\"\n[robot.set]\nhexa.h_m = 480\n[metrics]\n# the band\nband = [2, 1]\n[output.csv]\nsplit = true\n";
        let line = |key: &str| KeyError::at(key, "").located_in(text).line;
        assert_eq!(line("version"), Some(1));
        assert_eq!(line("robot.set.hexa.h_m"), Some(5));
        assert_eq!(line("metrics.band"), Some(8));
        assert_eq!(line("output.csv.split"), Some(10));
        assert_eq!(line("metrics.length"), None, "not in the file");
        assert_eq!(line("use"), None, "not at the top level");
        let dotted =
            KeyError::at("metrics.band", "").located_in("version = 1\nmetrics.band = [2, 1]\n");
        assert_eq!(dotted.line, Some(2));
        let kept = KeyError::at("version", "")
            .on_line(Some(9))
            .located_in(text);
        assert_eq!(kept.line, Some(9));
        assert_eq!(KeyError::whole_file("x").located_in(text).line, None);
    }
}
