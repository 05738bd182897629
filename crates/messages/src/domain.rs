//! Which iceoryx2 domain a process joins: the iceoryx2 configuration that
//! every node and every resource check of horizon uses.
//!
//! Two sets of processes whose configurations have a different
//! `global.prefix` or `global.root-path` cannot see each other's services or
//! shared memory, though they run on one machine: that is how the two halves
//! of a set spanning hosts are tested on one machine (issue 18), joined only
//! by `horizon-bridge` over zenoh.
//!
//! A process picks its domain with the environment variable
//! [`CONFIG_ENV`] (`HORIZON_IOX2_CONFIG=FILE`, an iceoryx2 config TOML),
//! read once, at the first [`config()`] (the first [`node`](crate::node) or
//! resource check). Without it the process uses iceoryx2's own lookup
//! (`config/iceoryx2.toml` in the working directory, the user's, the
//! system's, else the defaults), as before.

use std::path::Path;
use std::sync::OnceLock;

use iceoryx2::config::Config;

use crate::IpcError;

/// The environment variable naming the iceoryx2 config file of a process's domain.
pub const CONFIG_ENV: &str = "HORIZON_IOX2_CONFIG";

/// The largest config file read (an iceoryx2 config is a few kB).
const MAX_CONFIG_BYTES: u64 = 1 << 20;

static DOMAIN: OnceLock<Result<Config, IpcError>> = OnceLock::new();

/// The iceoryx2 configuration of this process's domain: the file named by
/// [`CONFIG_ENV`] (read and checked once, on the first call), else
/// iceoryx2's global configuration. A bad file is an error naming the
/// variable, the file and the key, every time it is asked for.
pub fn config() -> Result<&'static Config, IpcError> {
    // iceoryx2 logs to the console (here: "no config file was loaded");
    // keep it to errors unless IOX2_LOG_LEVEL says otherwise.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    match std::env::var_os(CONFIG_ENV) {
        None => Ok(Config::global_config()),
        Some(file) => DOMAIN
            .get_or_init(|| load(Path::new(&file)).map_err(|e| IpcError(format!("{CONFIG_ENV}: {e}"))))
            .as_ref()
            .map_err(Clone::clone),
    }
}

/// Reads an iceoryx2 config TOML (the whole schema of iceoryx2 0.10's
/// [`Config`]; absent keys keep iceoryx2's defaults). The error names the
/// file and, for a bad value, the key (`global.prefix`, …) and what was
/// expected.
pub fn load(file: &Path) -> Result<Config, IpcError> {
    let show = file.display();
    let meta = std::fs::metadata(file).map_err(|e| IpcError(format!("{show}: {e}")))?;
    if meta.len() > MAX_CONFIG_BYTES {
        return Err(IpcError(format!(
            "{show}: {} bytes, expected an iceoryx2 config TOML of at most {MAX_CONFIG_BYTES}",
            meta.len()
        )));
    }
    let text = std::fs::read_to_string(file).map_err(|e| IpcError(format!("{show}: {e}")))?;
    parse(&text).map_err(|e| IpcError(format!("{show}: {e}")))
}

/// Parses the text of an iceoryx2 config TOML; the error names the key.
pub fn parse(text: &str) -> Result<Config, String> {
    let de = toml::Deserializer::parse(text).map_err(|e| format!("not TOML: {}", e.message()))?;
    serde_path_to_error::deserialize::<_, Config>(de).map_err(|e| {
        let key = e.path().to_string();
        let inner = e.into_inner();
        if key == "." || key.is_empty() {
            format!("not an iceoryx2 config: {}", inner.message())
        } else {
            format!("key {key}: {}", inner.message())
        }
    })
}

/// The text of an iceoryx2 config for a domain of its own: `prefix` (the
/// start of every file name, e.g. `hzA_`) under `root` (the directory of
/// its service and node records). Every other setting is iceoryx2's
/// default. For tests and benches that need two domains on one machine.
pub fn config_text(prefix: &str, root: &Path) -> String {
    // A TOML basic string: escape the two characters that would end it.
    let esc = |s: &str| s.replace('\\', "\\\\").replace('"', "\\\"");
    let mut root = root.display().to_string();
    if !root.ends_with('/') {
        root.push('/');
    }
    format!("[global]\nprefix = \"{}\"\nroot-path = \"{}\"\n", esc(prefix), esc(&root))
}
