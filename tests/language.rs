//! The language encoder, for real: WordPiece tokens through the int8 MiniLM ONNX model in ort.

use langgrasp::perception::language::{TOKEN_FEATURE_DIM, TextEncoder, cosine};

#[test]
fn encoder_gives_384_features_per_token_deterministically() {
    let mut encoder = TextEncoder::load_default().expect("run `make deps` first");
    let a = encoder
        .encode("hand the red mug behind the bowl to me")
        .unwrap();
    let b = encoder
        .encode("hand the red mug behind the bowl to me")
        .unwrap();
    assert_eq!(a.tokens.first().map(String::as_str), Some("[CLS]"));
    assert_eq!(a.tokens.last().map(String::as_str), Some("[SEP]"));
    assert!(a.tokens.iter().any(|t| t == "mug"));
    assert_eq!(a.features.len(), a.tokens.len() * TOKEN_FEATURE_DIM);
    assert!(
        a.tokens.len() < 20,
        "padding must be off: {} tokens",
        a.tokens.len()
    );
    assert_eq!(a, b);
    assert!(a.features.iter().all(|x| x.is_finite()));
}

#[test]
fn a_paraphrase_is_closer_than_an_unrelated_sentence() {
    let mut encoder = TextEncoder::load_default().unwrap();
    let cup = encoder.encode("pass me the red cup").unwrap().sentence();
    let mug = encoder.encode("hand me the red mug").unwrap().sentence();
    let other = encoder
        .encode("the weather is sunny in the mountains today")
        .unwrap()
        .sentence();
    let (near, far) = (cosine(&cup, &mug), cosine(&cup, &other));
    assert!(near > far + 0.2, "paraphrase {near:.3}, unrelated {far:.3}");
}
