//! The contact stage over lanes of `wide` vectors: the same signatures and results as
//! [`crate::reference`], for speed.
