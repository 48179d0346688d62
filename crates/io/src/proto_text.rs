//! Test support: our `.proto` files read as text, so the wire structs' tests can check every
//! field against them (SSL-Vision, grSim, the SSL simulation protocol).

/// (message, field name, number, type) of every field of the given `.proto` texts.
pub(crate) fn fields(texts: &[&str]) -> Vec<(String, String, u64, String)> {
    let mut out = Vec::new();
    for text in texts {
        let mut message = String::new();
        for line in text.lines().map(|l| l.split("//").next().unwrap().trim()) {
            let words: Vec<&str> = line.split_whitespace().collect();
            match words.as_slice() {
                ["message", name, "{"] => message = name.to_string(),
                [label, ty, name, "=", number]
                    if ["required", "optional", "repeated"].contains(label) =>
                {
                    let number = number.trim_end_matches(';').parse().unwrap();
                    out.push((message.clone(), name.to_string(), number, ty.to_string()));
                }
                _ => {}
            }
        }
    }
    out
}
