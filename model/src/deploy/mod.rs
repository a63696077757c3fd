//! Deployment and retrieval laws of sections 2–5 (numeric).
