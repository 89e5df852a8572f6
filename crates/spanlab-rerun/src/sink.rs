//! Where a recording goes: an `.rrd` file (written to a temporary, renamed when finished),
//! a live viewer over gRPC, or a viewer spawned for the occasion; any combination.

use std::net::{TcpStream, ToSocketAddrs};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use rerun::external::re_uri::ProxyUri;
use rerun::sink::{FileSink, GrpcSink, LogSink};
use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::RerunError;

/// The viewer address `--connect` uses when given without a URL.
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Destinations of one recording.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Sinks {
    /// Save to this `.rrd` file.
    pub rrd: Option<PathBuf>,
    /// Stream live to the viewer at this `rerun+http://HOST:PORT/proxy` URL.
    pub connect: Option<String>,
    /// Start a viewer (the `rerun` executable on PATH) and stream to it.
    pub spawn: bool,
}

impl Sinks {
    /// True when there is nowhere to send a recording.
    pub fn is_empty(&self) -> bool {
        self.rrd.is_none() && self.connect.is_none() && !self.spawn
    }
}

/// What [`Recorder::finish`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Finished {
    /// The `.rrd` file written, with its size in bytes.
    pub rrd: Option<(PathBuf, u64)>,
    /// The viewer URL streamed to, if any.
    pub streamed_to: Option<String>,
    /// Why streaming was skipped (an unreachable viewer), if it was asked for and failed.
    pub stream_error: Option<String>,
    /// Wall time from [`Recorder::open`] to the end of [`Recorder::finish`], in seconds.
    pub elapsed_s: f64,
}

/// An open recording stream and the bookkeeping to finish it cleanly.
pub struct Recorder {
    rec: RecordingStream,
    /// The `.rrd` file's temporary (removed unless committed).
    file: Option<spanlab_io::PendingFile>,
    streamed_to: Option<String>,
    stream_error: Option<String>,
    started: Instant,
}

/// Parses a viewer URL (`rerun+http://HOST:PORT/proxy`); the error says what is expected.
fn parse_viewer_url(url: &str) -> Result<ProxyUri, String> {
    url.parse().map_err(|e| {
        format!("`{url}` is not a viewer URL ({e}); expected rerun+http://HOST:PORT/proxy")
    })
}

/// Checks a viewer URL's form, before any work (whether a viewer listens there is checked
/// when the recording opens).
pub fn check_viewer_url(url: &str) -> Result<(), String> {
    parse_viewer_url(url).map(|_| ())
}

/// Parses a viewer URL and checks that something listens there (one TCP connection, 2 s).
fn probe_viewer(url: &str) -> Result<ProxyUri, String> {
    let uri = parse_viewer_url(url)?;
    let host = uri.origin.host.to_string();
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let addrs: Vec<_> = (host, uri.origin.port)
        .to_socket_addrs()
        .map_err(|e| format!("cannot resolve the viewer host `{host}` of {url}: {e}"))?
        .collect();
    let mut last = None;
    for a in &addrs {
        match TcpStream::connect_timeout(a, Duration::from_secs(2)) {
            Ok(_) => return Ok(uri),
            Err(e) => last = Some(e),
        }
    }
    Err(format!(
        "no Rerun viewer answers at {url} ({}); start one with `rerun` (pip install rerun-sdk==0.36.3), \
         or pass --spawn",
        last.map_or_else(|| "no address".to_string(), |e| e.to_string())
    ))
}

impl Recorder {
    /// Opens a recording named `recording_name` of the application `app_id` on `sinks`.
    ///
    /// The file, if any, is created at once as a temporary beside its final name (so an
    /// unwritable folder fails here, before any work). An unreachable viewer is not an error
    /// here: the recording goes on to the other sinks and [`Finished::stream_error`] says why.
    pub fn open(
        app_id: &'static str,
        recording_name: &str,
        sinks: &Sinks,
    ) -> Result<Self, RerunError> {
        let started = Instant::now();
        let mut list: Vec<Box<dyn LogSink>> = Vec::new();
        let mut file = None;
        if let Some(path) = &sinks.rrd {
            let pending = spanlab_io::PendingFile::new(path).map_err(|e| RerunError::File {
                path: path.clone(),
                reason: e.reason,
            })?;
            let sink = FileSink::new(pending.path()).map_err(|e| RerunError::File {
                path: path.clone(),
                reason: e.to_string(),
            })?;
            list.push(Box::new(sink));
            file = Some(pending);
        }
        let mut streamed_to = None;
        let mut stream_error = None;
        if sinks.spawn {
            let opts = rerun::SpawnOptions::default();
            match rerun::spawn(&opts) {
                Ok(_) => {
                    // The viewer takes a moment to listen: poll for up to 20 s.
                    let url = format!("rerun+http://{}/proxy", opts.connect_addr());
                    let deadline = Instant::now() + Duration::from_secs(20);
                    let mut probed = probe_viewer(&url);
                    while probed.is_err() && Instant::now() < deadline {
                        std::thread::sleep(Duration::from_millis(200));
                        probed = probe_viewer(&url);
                    }
                    match probed {
                        Ok(uri) => {
                            list.push(Box::new(GrpcSink::new(uri)));
                            streamed_to = Some(url);
                        }
                        Err(_) => {
                            stream_error = Some(format!(
                                "--spawn: the viewer started but did not listen at {url} within 20 s"
                            ))
                        }
                    }
                }
                Err(e) => {
                    stream_error = Some(format!(
                        "--spawn: cannot start a viewer ({e}); install it with \
                         `pip install rerun-sdk==0.36.3` so that `rerun` is on PATH"
                    ))
                }
            }
        }
        if let Some(url) = &sinks.connect
            && streamed_to.as_deref() != Some(url.as_str())
        {
            match probe_viewer(url) {
                Ok(uri) => {
                    list.push(Box::new(GrpcSink::new(uri)));
                    streamed_to = Some(url.clone());
                }
                Err(e) => stream_error = Some(e),
            }
        }
        let rec = if list.is_empty() {
            RecordingStreamBuilder::new(app_id)
                .recording_name(recording_name)
                .buffered()?
        } else {
            RecordingStreamBuilder::new(app_id)
                .recording_name(recording_name)
                .set_sinks(list)?
        };
        Ok(Self {
            rec,
            file,
            streamed_to,
            stream_error,
            started,
        })
    }

    /// The stream to log to.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Flushes every sink, closes the file and renames it to its final name.
    pub fn finish(mut self) -> Result<Finished, RerunError> {
        // Take what finishing needs; the emptied recorder then drops without side effects.
        let file = self.file.take();
        let streamed_to = self.streamed_to.take();
        let stream_error = self.stream_error.take();
        let started = self.started;
        let rec = self.rec.clone();
        drop(self);
        let flushed = rec.flush_with_timeout(Duration::from_secs(20));
        rec.disconnect();
        drop(rec);
        let mut stream_error = stream_error;
        // A flush failure with a live viewer attached is the viewer's (the file sink
        // flushes to disk); without one it is the file's.
        let file_flush_error = match (flushed, &streamed_to) {
            (Err(e), Some(url)) => {
                stream_error.get_or_insert(format!("streaming to {url} did not finish: {e}"));
                None
            }
            (Err(e), None) => Some(e),
            (Ok(()), _) => None,
        };
        let rrd = match file {
            Some(pending) => {
                let path = pending.target().to_path_buf();
                if let Some(e) = file_flush_error {
                    return Err(RerunError::File {
                        path,
                        reason: format!("flushing the recording failed: {e}"),
                    });
                }
                let bytes = pending.commit().map_err(|e| RerunError::File {
                    path: path.clone(),
                    reason: e.reason,
                })?;
                Some((path, bytes))
            }
            None => None,
        };
        Ok(Finished {
            rrd,
            streamed_to,
            stream_error,
            elapsed_s: started.elapsed().as_secs_f64(),
        })
    }

    /// Abandons the recording: the temporary file, if any, is removed and nothing is renamed
    /// (as when a recorder is dropped unfinished, e.g. on a panic).
    pub fn abandon(self) {
        drop(self);
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // Unfinished (an error or a panic while logging): stop writing, then the pending
        // file's temporary is removed as it drops.
        if let Some(pending) = self.file.take() {
            self.rec.disconnect();
            drop(pending);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_closed_port_is_reported_with_the_fix() {
        let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        let port = l.local_addr().expect("addr").port();
        drop(l);
        let e = probe_viewer(&format!("rerun+http://127.0.0.1:{port}/proxy")).expect_err("refused");
        assert!(
            e.contains("no Rerun viewer answers") && e.contains("--spawn"),
            "{e}"
        );
        let e = probe_viewer("http://nowhere").expect_err("refused");
        assert!(e.contains("not a viewer URL"), "{e}");
    }
}
