#![no_main]
// The body is odocab_fuzz::dbc_decode (crates/fuzz), which ./test replays on the corpus.
libfuzzer_sys::fuzz_target!(|data: &[u8]| odocab_fuzz::dbc_decode(data));
