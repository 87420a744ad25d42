//! Parsed network files, kept by their text for the life of the loaded library.
//!
//! Every `fmi2Instantiate` and `fmi2Reset` reads `<resources>/rbf_network.json`, and every
//! `network_file` setter reads its file. Parsing and validating the JSON (31 kB, 216
//! neurons) costs far more than reading it, and a host that creates many instances in one
//! process (a sweep, a fuzzer, a Monte Carlo study) parses the same text again each time.
//! The file is still read on every call; only its parse is shared, keyed by the exact
//! text, so an edited file (any byte different, whatever its length or modification time)
//! is parsed anew, and two files with different contents never share a network. A
//! network depends on nothing but its text (the path only names the file in errors,
//! which are never kept), so a hit is the network a fresh parse would give, bit for bit.
//!
//! Bounded: at most [`MAX_ENTRIES`] texts of at most [`MAX_TEXT_BYTES`] each (the least
//! recently used goes first), and [`release_all`] frees everything (the library's unload
//! hook in `lib.rs`). Thread-safe: one mutex, held for the lookup and the insertion but
//! not the parse.

use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use suspension::rbf::{RbfError, RbfNetwork};

/// Most network texts kept (a host switching between more files parses the extra ones).
pub const MAX_ENTRIES: usize = 8;

/// Largest text kept (4 MiB); a bigger file is parsed on every read.
pub const MAX_TEXT_BYTES: usize = 1 << 22;

struct Entry {
    text: Box<str>,
    network: Arc<RbfNetwork>,
}

/// Parsed networks by their text, most recently used last.
#[derive(Default)]
pub struct NetworkCache {
    entries: Mutex<Vec<Entry>>,
}

impl NetworkCache {
    pub const fn new() -> Self {
        NetworkCache {
            entries: Mutex::new(Vec::new()),
        }
    }

    fn entries(&self) -> MutexGuard<'_, Vec<Entry>> {
        // Entries are pushed or removed whole, so a lock poisoned by a panic elsewhere
        // still guards a consistent list.
        self.entries.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// [`RbfNetwork::load`] of `path`: the same network and the same errors, the parse
    /// skipped when this text was parsed before.
    pub fn load(&self, path: &Path) -> Result<RbfNetwork, RbfError> {
        let text = RbfNetwork::read_file(path)?;
        if let Some(known) = self.lookup(&text) {
            return Ok((*known).clone());
        }
        let network = RbfNetwork::from_json_str(&text, &path.display().to_string())?;
        if text.len() <= MAX_TEXT_BYTES {
            self.insert(text, Arc::new(network.clone()));
        }
        Ok(network)
    }

    fn lookup(&self, text: &str) -> Option<Arc<RbfNetwork>> {
        let mut e = self.entries();
        let i = e.iter().position(|x| *x.text == *text)?;
        let hit = e.remove(i);
        let network = Arc::clone(&hit.network);
        e.push(hit);
        Some(network)
    }

    fn insert(&self, text: String, network: Arc<RbfNetwork>) {
        let mut e = self.entries();
        // Another thread may have parsed the same text meanwhile: keep one entry.
        e.retain(|x| *x.text != *text);
        if e.len() >= MAX_ENTRIES {
            e.remove(0);
        }
        e.push(Entry {
            text: text.into_boxed_str(),
            network,
        });
    }

    /// Number of texts kept.
    pub fn len(&self) -> usize {
        self.entries().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether this exact text is kept (for tests).
    pub fn contains(&self, text: &str) -> bool {
        self.entries().iter().any(|x| *x.text == *text)
    }

    /// Drops every entry and the list's memory. Skips the clearing (and blocks no one) if
    /// another thread holds the lock at that moment.
    pub fn clear(&self) {
        let mut e = match self.entries.try_lock() {
            Ok(e) => e,
            Err(std::sync::TryLockError::Poisoned(p)) => p.into_inner(),
            Err(std::sync::TryLockError::WouldBlock) => return,
        };
        // Replace, not clear: `clear` keeps the capacity.
        *e = Vec::new();
    }
}

/// The library's cache (every instance of this copy of the library shares it).
pub static NETWORKS: NetworkCache = NetworkCache::new();

/// [`NetworkCache::load`] on the library's cache.
pub fn load(path: &Path) -> Result<RbfNetwork, RbfError> {
    NETWORKS.load(path)
}

/// Frees the library's cache. For the unload hook: Rust never drops a static, and a host
/// that loads a fresh copy of the library per simulation (fmpy's `simulate_fmu`) would
/// otherwise keep each copy's networks after `dlclose`.
pub fn release_all() {
    NETWORKS.clear();
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn shipped(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("resources")
            .join(name)
    }

    fn tmp_file(name: &str, text: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "fmu_controller_cache_{}_{name}",
            std::process::id()
        ));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("net.json");
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn a_hit_is_the_fresh_parse_and_an_edited_text_is_parsed_again() {
        let cache = NetworkCache::new();
        let shipped_net = RbfNetwork::load(&shipped("rbf_network.json")).unwrap();
        let text = shipped_net.to_json_string();
        let p = tmp_file("edit", &text);
        let first = cache.load(&p).unwrap();
        assert_eq!(cache.len(), 1);
        assert!(cache.contains(&text));
        let second = cache.load(&p).unwrap();
        assert_eq!(cache.len(), 1, "the same text is one entry");
        let fresh = RbfNetwork::load(&p).unwrap();
        for n in [&first, &second] {
            assert_eq!(n.to_json_string(), fresh.to_json_string());
        }
        // Two weights swapped: the same length (and, written at once, likely the same
        // modification time), another text: keyed by the text, parsed again.
        let (w0, w1) = (fresh.weights()[0], fresh.weights()[1]);
        assert_ne!(w0.to_bits(), w1.to_bits());
        let mut edited_net = fresh.clone();
        edited_net.weights_mut().swap(0, 1);
        let edited = edited_net.to_json_string();
        assert_eq!(edited.len(), text.len());
        assert_ne!(edited, text);
        std::fs::write(&p, &edited).unwrap();
        let third = cache.load(&p).unwrap();
        assert_eq!(third.weights()[0].to_bits(), w1.to_bits());
        assert_eq!(third.weights()[1].to_bits(), w0.to_bits());
        assert_eq!(
            third.to_json_string(),
            RbfNetwork::load(&p).unwrap().to_json_string()
        );
        assert_eq!(cache.len(), 2);
        assert!(cache.contains(&edited));
        cache.clear();
        assert!(cache.is_empty());
    }

    #[test]
    fn errors_are_those_of_a_plain_load_and_are_not_kept() {
        let cache = NetworkCache::new();
        let p = tmp_file("bad", "{\"format\": \"mrd-aas-rbf\", \"version\": ");
        assert_eq!(
            cache.load(&p).unwrap_err().to_string(),
            RbfNetwork::load(&p).unwrap_err().to_string()
        );
        let missing = p.with_file_name("missing.json");
        assert_eq!(
            cache.load(&missing).unwrap_err().to_string(),
            RbfNetwork::load(&missing).unwrap_err().to_string()
        );
        assert!(cache.is_empty());
    }

    #[test]
    fn the_least_recently_used_text_goes_first() {
        let cache = NetworkCache::new();
        let base = RbfNetwork::load(&shipped("rbf_network.json")).unwrap();
        let texts: Vec<String> = (0..=MAX_ENTRIES)
            .map(|k| {
                let mut n = base.clone();
                n.set_description(format!("variant {k}"));
                n.to_json_string()
            })
            .collect();
        let paths: Vec<PathBuf> = texts
            .iter()
            .enumerate()
            .map(|(k, t)| tmp_file(&format!("lru{k}"), t))
            .collect();
        for p in &paths[..MAX_ENTRIES] {
            cache.load(p).unwrap();
        }
        // Touch the oldest: the second oldest is evicted by the next new text.
        cache.load(&paths[0]).unwrap();
        cache.load(&paths[MAX_ENTRIES]).unwrap();
        assert_eq!(cache.len(), MAX_ENTRIES);
        assert!(cache.contains(&texts[0]));
        assert!(!cache.contains(&texts[1]));
        assert!(cache.contains(&texts[MAX_ENTRIES]));
    }

    #[test]
    fn threads_loading_at_once_get_the_same_network() {
        let cache = Arc::new(NetworkCache::new());
        let p = shipped("network_wide.json");
        let fresh = RbfNetwork::load(&p).unwrap().to_json_string();
        let got: Vec<String> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..4)
                .map(|_| {
                    let (c, p) = (Arc::clone(&cache), p.clone());
                    s.spawn(move || {
                        (0..20)
                            .map(|_| c.load(&p).unwrap().to_json_string())
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
        });
        assert_eq!(got.len(), 80);
        assert!(got.iter().all(|g| *g == fresh));
        assert_eq!(cache.len(), 1);
    }
}
