//! Digests as text: a leaf that every writer of hashes (the files, the manifest, the
//! configuration hash of a plan) uses, so none of them imports another for it.

/// Bytes as lowercase hex.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
