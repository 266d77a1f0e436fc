//! Long evaluate requests on several threads: parsed, computed and encoded in contiguous
//! shares of their samples, with the answer (and every error) of one thread, byte for byte.
//! `hexaslide evaluate` uses every core (at most four); the service lends a request the
//! workers that are idle (`service::state`).
//!
//! Each sample is independent of the others in all three steps: a sample's JSON text parses
//! to the same value alone as inside the request, its answer is computed alone, and its
//! answer's JSON is the same alone as inside the response. So the request's samples are cut
//! into shares, one per thread, and the shares' results joined in order.

use super::error::{ApiError, from_json, has_negative_zero};
use super::evaluate::{
    EvaluateRequest, EvaluateResponse, SampleIn, SampleOut, evaluate_samples, prepare_request, response,
};
use super::robots::Robots;

/// Fewer samples than this are parsed, computed and encoded on one thread (a thread's start
/// costs tens of microseconds, a sample one to ten).
pub const PARALLEL_SAMPLES: usize = 512;

/// Samples encoded by each thread per block of [`encode_evaluate`].
pub const ENCODE_BLOCK: usize = 4096;

/// The threads for `n` samples: one below [`PARALLEL_SAMPLES`], else `threads` (1 to 64).
fn threads_for(n: usize, threads: usize) -> usize {
    if n < PARALLEL_SAMPLES { 1 } else { threads.clamp(1, 64) }
}

/// The shares' results joined in order, or the first share's error: the first share's Vec
/// grows into the whole (with room for `more` after it), the others moved in once.
fn join<T, E>(parts: Vec<Result<Vec<T>, E>>, more: usize) -> Result<Vec<T>, E> {
    let mut parts = parts.into_iter();
    let mut all = parts.next().unwrap_or_else(|| Ok(Vec::new()))?;
    let rest: Vec<Vec<T>> = parts.collect::<Result<_, E>>()?;
    all.reserve_exact(rest.iter().map(Vec::len).sum::<usize>() + more);
    for mut part in rest {
        all.append(&mut part);
    }
    Ok(all)
}

/// Runs `work` on each item of `shares` on its own thread (the first on this one) and
/// returns the results in order.
fn on_threads<S: Send, R: Send>(shares: Vec<S>, work: impl Fn(usize, S) -> R + Sync) -> Vec<R> {
    let mut shares = shares.into_iter().enumerate();
    let Some((_, first)) = shares.next() else { return Vec::new() };
    std::thread::scope(|scope| {
        let work = &work;
        let handles: Vec<_> = shares.map(|(k, s)| scope.spawn(move || work(k, s))).collect();
        let mut out = vec![work(0, first)];
        out.extend(handles.into_iter().map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))));
        out
    })
}

/// [`from_json`] of an evaluate request, its samples parsed on `threads` threads: the same
/// value, and for a text [`from_json`] refuses, its error (from [`from_json`] of the whole
/// text, which also takes every text this does not recognise).
///
/// The samples array is cut, without reading it, at a `,{` near each thread's share of its
/// bytes. Each piece but the last, bracketed, must parse as a non-empty array of samples (a
/// cut that fell inside a sample fails this); the last piece is parsed with the rest of the
/// request, as the request whose samples array starts at the last cut. When
/// every piece parses, the whole text is that last request with the other pieces' samples
/// before its own: a valid request with the same fields, whose samples are the pieces'
/// samples in order. Anything else goes to [`from_json`] of the whole text.
pub fn parse_evaluate(text: &str, threads: usize) -> Result<EvaluateRequest, ApiError> {
    if let Some(req) = parse_in_pieces(text, threads) {
        return Ok(req);
    }
    from_json(text)
}

/// [`parse_evaluate`]'s parse in pieces alone: `None` where it hands the text to
/// [`from_json`] (a short text, one thread, anything unusual or refused).
pub fn parse_in_pieces(text: &str, threads: usize) -> Option<EvaluateRequest> {
    if text.len() < PARALLEL_BYTES * threads {
        return None;
    }
    parse_in_pieces_any_length(text, threads)
}

/// Bytes of request text per thread below which one thread parses it all.
pub const PARALLEL_BYTES: usize = 64 * 1024;

/// [`parse_in_pieces`] of a text of any length (the fuzz target's: its texts are short, and
/// the cuts must be checked on them too).
pub fn parse_in_pieces_any_length(text: &str, threads: usize) -> Option<EvaluateRequest> {
    if threads < 2 {
        return None;
    }
    let bytes = text.as_bytes();
    // Just after the samples array's `[`.
    let first = samples_array(bytes)?;
    // The cuts: the first `,{` (spaces allowed between) after each share of the bytes; the
    // last one ends the pieces parsed alone. The texts after the array are usually short:
    // the last share is a twentieth of a thread's. Where no `,{` follows a share's end (a
    // short array, or long texts after it), the pieces before are all there are. A cut is
    // (the comma, the `{` after it).
    let share = (bytes.len() - first) as f64 / (threads as f64 + 0.05);
    let mut cuts = vec![(first, first)];
    for k in 1..=threads {
        let from = (first + (share * k as f64) as usize).max(cuts[k - 1].1 + 1);
        match next_cut(bytes, from) {
            Some(cut) => cuts.push(cut),
            None => break,
        }
    }
    if cuts.len() < 2 {
        return None;
    }
    let pieces: Vec<&str> = cuts.windows(2).map(|w| &text[w[0].1..w[1].0]).collect();
    let last = cuts.last().expect("two cuts at least").1;
    let rest = format!("{}[{}", &text[..first - 1], &text[last..]);
    let parts = on_threads(pieces, |_, piece: &str| parse_piece(piece).ok_or(()));
    // The last piece with the rest of the request.
    let mut req: EvaluateRequest = from_json(&rest).ok()?;
    let tail = std::mem::take(&mut req.samples);
    let mut samples = join(parts, tail.len()).ok()?;
    samples.extend(tail);
    req.samples = samples;
    Some(req)
}

/// Where the text's samples array starts (just after its `[`), found by reading the request
/// object's keys in order and skipping the values before it; `None` for anything unusual (an
/// escaped key, a `samples` that is not an array), which then goes to [`from_json`].
fn samples_array(b: &[u8]) -> Option<usize> {
    let mut i = skip_space(b, 0);
    (b.get(i) == Some(&b'{')).then_some(())?;
    i += 1;
    loop {
        i = skip_space(b, i);
        (b.get(i) == Some(&b'"')).then_some(())?;
        let end = i + 1 + b[i + 1..].iter().position(|&c| c == b'"' || c == b'\\')?;
        (b[end] == b'"').then_some(())?;
        let key = &b[i + 1..end];
        i = skip_space(b, end + 1);
        (b.get(i) == Some(&b':')).then_some(())?;
        i = skip_space(b, i + 1);
        if key == b"samples" {
            return (b.get(i) == Some(&b'[')).then_some(i + 1);
        }
        i = skip_value(b, i)?;
        i = skip_space(b, i);
        (b.get(i) == Some(&b',')).then_some(())?;
        i += 1;
    }
}

fn skip_space(b: &[u8], mut i: usize) -> usize {
    while matches!(b.get(i), Some(b' ' | b'\t' | b'\n' | b'\r')) {
        i += 1;
    }
    i
}

/// The end of the JSON value starting at `i` (its brackets balanced, its strings skipped;
/// not validated: the rest of the request is parsed by [`from_json`] later).
fn skip_value(b: &[u8], mut i: usize) -> Option<usize> {
    let mut depth = 0usize;
    loop {
        match *b.get(i)? {
            b'"' => {
                i += 1;
                loop {
                    match *b.get(i)? {
                        b'\\' => i += 2,
                        b'"' => break,
                        _ => i += 1,
                    }
                }
            }
            b'[' | b'{' => depth += 1,
            b']' | b'}' => depth = depth.checked_sub(1)?,
            b',' if depth == 0 => return Some(i),
            _ => {}
        }
        i += 1;
        if depth == 0 && matches!(b.get(i), Some(b',' | b'}' | b' ' | b'\t' | b'\n' | b'\r')) {
            return Some(i);
        }
    }
}

/// The first `,` at or after `from` followed (after spaces) by a `{`, and that `{`.
fn next_cut(b: &[u8], mut from: usize) -> Option<(usize, usize)> {
    loop {
        let comma = from + memchr::memchr(b',', b.get(from..)?)?;
        let j = skip_space(b, comma + 1);
        if b.get(j) == Some(&b'{') {
            return Some((comma, j));
        }
        from = comma + 1;
    }
}

/// The samples of a piece of the samples array: one or more elements separated by commas,
/// parsed as [`from_json`] parses them, in a copy of the piece bracketed as an array (a parse
/// that ends inside the piece text itself builds an error whose line and column cost a pass
/// over the piece), into room for as many samples as the piece has `{` (every sample has one;
/// a long array grown by doubling was copied about twice over).
///
/// sonic-rs reads a negative zero as +0, and [`from_json`] scans the whole text for one
/// first. Here sonic-rs parses first, and only the samples that hold a zero are scanned, in
/// their own text: the piece is parsed again by serde_json when one of them may hold a
/// negative zero. (On random numbers, where every `-0.` is a hit, the scan of the whole piece
/// took a tenth of the parse.)
fn parse_piece(piece: &str) -> Option<Vec<SampleIn>> {
    let mut array = String::with_capacity(piece.len() + 2);
    array.push('[');
    array.push_str(piece);
    array.push(']');
    let room = Room(memchr::memchr_iter(b'{', piece.as_bytes()).count());
    let de = &mut sonic_rs::Deserializer::from_str(&array);
    let samples = serde::de::DeserializeSeed::deserialize(room, &mut *de).ok()?;
    de.end().ok()?;
    if samples.is_empty() {
        return None;
    }
    if !may_hold_negative_zero(piece.as_bytes(), &samples) {
        return Some(samples);
    }
    let de = &mut serde_json::Deserializer::from_str(&array);
    let samples = serde::de::DeserializeSeed::deserialize(room, &mut *de).ok()?;
    de.end().ok()?;
    Some(samples)
}

/// Whether the text of `samples`, parsed from `piece`, may hold a negative zero: [`has_negative_zero`] of the text of each sample that holds a zero (a
/// negative zero is read as one), or of the whole piece where the samples' texts cannot be
/// told apart.
///
/// The piece parsed as samples, so its only strings are the samples' keys (no key of a sample
/// or of its wrench holds a `{`), and each of its `{` opens a sample (after the piece's start
/// or a `,`) or a wrench (after a `:`).
fn may_hold_negative_zero(piece: &[u8], samples: &[SampleIn]) -> bool {
    let zeros: Vec<usize> = (0..samples.len()).filter(|&i| holds_zero(&samples[i])).collect();
    if zeros.is_empty() {
        return false;
    }
    let starts: Vec<usize> = memchr::memchr_iter(b'{', piece)
        .filter(|&k| !matches!(piece[..k].iter().rev().find(|c| !c.is_ascii_whitespace()), Some(b':')))
        .collect();
    if starts.len() != samples.len() {
        return has_negative_zero(piece);
    }
    zeros
        .iter()
        .any(|&i| has_negative_zero(&piece[starts[i]..starts.get(i + 1).copied().unwrap_or(piece.len())]))
}

/// Whether a number of `s` is zero (either sign).
fn holds_zero(s: &SampleIn) -> bool {
    // Every field named: a field added to SampleIn fails to compile here until it is looked at.
    let SampleIn { t, pose, velocity, acceleration, wrench } = s;
    let wrench = wrench.iter().flat_map(|w| w.force.iter().chain(&w.moment));
    std::iter::once(t).chain(pose).chain(velocity).chain(acceleration).chain(wrench).any(|&v| v == 0.0)
}

/// An array of samples read into a `Vec` with room for this many.
#[derive(Clone, Copy)]
struct Room(usize);

impl<'de> serde::de::DeserializeSeed<'de> for Room {
    type Value = Vec<SampleIn>;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Room {
    type Value = Vec<SampleIn>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a sequence")
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut samples = Vec::with_capacity(self.0);
        while let Some(s) = seq.next_element()? {
            samples.push(s);
        }
        Ok(samples)
    }
}

/// [`super::evaluate::evaluate_with`] on `threads` threads, each on a contiguous share of the
/// samples, `between` called by each before every [`super::evaluate::CHUNK_SAMPLES`] of its
/// samples: the same answer (each sample is computed alone), and for a request with bad
/// samples the error of the first of them.
pub fn evaluate_parallel<E: From<ApiError> + Send>(
    robots: &Robots,
    req: &EvaluateRequest,
    max_samples: usize,
    threads: usize,
    between: impl Fn() -> Result<(), E> + Sync,
) -> Result<EvaluateResponse, E> {
    let (p, include) = prepare_request(robots, req, max_samples)?;
    let share = req.samples.len().div_ceil(threads_for(req.samples.len(), threads));
    let parts = on_threads(req.samples.chunks(share).collect(), |k, chunk: &[SampleIn]| {
        evaluate_samples(&p, include, chunk, k * share, &between)
    });
    Ok(response(&p, req, include, join(parts, 0)?))
}

/// The compact JSON of `resp` and a newline, exactly `serde_json::to_writer`'s bytes and then
/// `\n`, handed to `sink` piece by piece in order: the samples encoded on `threads` threads,
/// [`ENCODE_BLOCK`] samples a thread at a time (so a long answer is never held whole here).
pub fn encode_evaluate<E: From<serde_json::Error>>(
    resp: &EvaluateResponse,
    threads: usize,
    mut sink: impl FnMut(&[u8]) -> Result<(), E>,
) -> Result<(), E> {
    encode_evaluate_pieces(resp, threads, |piece| {
        sink(&piece)?;
        Ok(piece)
    })
}

/// [`encode_evaluate`] handing `sink` each piece as its own buffer; `sink` gives back the
/// buffer for a later piece (the same one, to reuse it, or a new one, to keep the piece).
pub fn encode_evaluate_pieces<E: From<serde_json::Error>>(
    resp: &EvaluateResponse,
    threads: usize,
    mut sink: impl FnMut(Vec<u8>) -> Result<Vec<u8>, E>,
) -> Result<(), E> {
    let threads = threads_for(resp.samples.len(), threads);
    let (head, tail) = envelope(resp)?;
    sink(head)?;
    // Each thread owns its buffer while it encodes (buffers side by side in one Vec, each
    // thread writing its own's length at every push, made the two threads slower than one).
    let mut buffers = vec![Vec::new(); threads];
    for (b, block) in resp.samples.chunks(ENCODE_BLOCK * threads).enumerate() {
        let share = block.len().div_ceil(threads);
        let shares: Vec<_> = buffers.drain(..).zip(block.chunks(share)).collect();
        let done = on_threads(shares, |k, (mut buf, part): (Vec<u8>, &[SampleOut])| {
            buf.clear();
            for (j, sample) in part.iter().enumerate() {
                if b + k + j > 0 {
                    buf.push(b',');
                }
                encode_sample(&mut buf, sample)?;
                if j == 0 {
                    // Room for the rest at about the first one's size (a buffer grown by
                    // doubling was copied about twice over).
                    buf.reserve((part.len() - 1) * (buf.len() + buf.len() / 8));
                }
            }
            Ok::<_, serde_json::Error>(buf)
        });
        for d in done {
            buffers.push(sink(d?)?);
        }
        buffers.resize_with(threads, Vec::new);
    }
    sink(tail).map(drop)
}

/// The JSON of `resp` without its samples, cut where they go: the text before the first
/// sample (ending in `"samples":[`) and the text after the last (from `]`, the fields after
/// the samples and a newline).
fn envelope(resp: &EvaluateResponse) -> Result<(Vec<u8>, Vec<u8>), serde_json::Error> {
    let mut head = serde_json::to_vec(&EvaluateResponse {
        robot: resp.robot.clone(),
        link_model: resp.link_model,
        friction: resp.friction,
        link_inertia: resp.link_inertia,
        samples: Vec::new(),
        ok: resp.ok,
        violation_count: resp.violation_count,
    })?;
    const SAMPLES: &[u8] = b"\"samples\":[";
    let at = head.windows(SAMPLES.len()).position(|w| w == SAMPLES).expect("the answer has samples")
        + SAMPLES.len();
    let mut tail = head.split_off(at);
    tail.push(b'\n');
    Ok((head, tail))
}

/// An evaluate answer computed and encoded a chunk of samples at a time, for an answer sent
/// as it is computed: [`EvaluateCursor::head`], then each [`EvaluateCursor::next_chunk`], then
/// [`EvaluateCursor::tail`] are, joined, exactly [`encode_evaluate`]'s bytes of the whole
/// answer. The request's checks (robot, options, sample count) are made by
/// [`EvaluateCursor::new`]; a sample's own error comes with the chunk that holds it.
#[derive(Debug)]
pub struct EvaluateCursor {
    req: EvaluateRequest,
    p: super::evaluate::Prepared,
    include: super::evaluate::Include,
    next: usize,
    violations: usize,
    /// The kind of each violation in the chunks computed since [`Self::take_violation_kinds`].
    kinds: Vec<String>,
}

impl EvaluateCursor {
    /// Checks `req` (as [`evaluate_parallel`] does before any sample) and starts at its first
    /// sample.
    pub fn new(robots: &Robots, req: EvaluateRequest, max_samples: usize) -> Result<Self, ApiError> {
        let (p, include) = prepare_request(robots, &req, max_samples)?;
        Ok(Self { req, p, include, next: 0, violations: 0, kinds: Vec::new() })
    }

    /// The samples of the request.
    pub fn count(&self) -> usize {
        self.req.samples.len()
    }

    /// The samples computed so far.
    pub fn position(&self) -> usize {
        self.next
    }

    /// Whether every sample was computed.
    pub fn is_done(&self) -> bool {
        self.next >= self.req.samples.len()
    }

    /// The answer's text before its first sample.
    pub fn head(&self) -> Result<Vec<u8>, serde_json::Error> {
        Ok(envelope(&self.summary())?.0)
    }

    /// The answer's text after its last sample (`ok` and `violation_count` sum over the
    /// samples computed, all of them once [`Self::is_done`]).
    pub fn tail(&self) -> Result<Vec<u8>, serde_json::Error> {
        Ok(envelope(&self.summary())?.1)
    }

    fn summary(&self) -> EvaluateResponse {
        let mut r = response(&self.p, &self.req, self.include, Vec::new());
        if let Some(n) = r.violation_count.as_mut() {
            *n = self.violations;
            r.ok = Some(self.violations == 0);
        }
        r
    }

    /// The next `n` samples (fewer at the end), computed and encoded on `threads` threads
    /// (each a contiguous share), with the comma before each but the answer's first;
    /// `between` is called by each thread before every [`super::evaluate::CHUNK_SAMPLES`] of
    /// its samples. On an error (the first bad sample's) the cursor does not move.
    pub fn next_chunk<E: From<ApiError> + From<serde_json::Error> + Send>(
        &mut self,
        n: usize,
        threads: usize,
        between: impl Fn() -> Result<(), E> + Sync,
    ) -> Result<Vec<u8>, E> {
        let first = self.next;
        let end = (first + n).min(self.req.samples.len());
        let chunk = &self.req.samples[first..end];
        let share = chunk.len().div_ceil(threads_for(chunk.len(), threads)).max(1);
        let (p, include) = (&self.p, self.include);
        let parts = on_threads(chunk.chunks(share).collect(), |k, part: &[SampleIn]| {
            let start = first + k * share;
            let samples = evaluate_samples(p, include, part, start, &between)?;
            let mut buf = Vec::new();
            let mut kinds = Vec::new();
            for (j, sample) in samples.iter().enumerate() {
                if start + j > 0 {
                    buf.push(b',');
                }
                encode_sample(&mut buf, sample)?;
                kinds.extend(sample.violations.iter().flatten().map(|v| v.kind.clone()));
            }
            Ok::<_, E>((buf, kinds))
        });
        let mut out = Vec::new();
        let mut kinds = Vec::new();
        for part in parts {
            let (buf, k) = part?;
            if out.is_empty() {
                out = buf;
            } else {
                out.extend_from_slice(&buf);
            }
            kinds.extend(k);
        }
        self.next = end;
        self.violations += kinds.len();
        self.kinds.extend(kinds);
        Ok(out)
    }

    /// The kind of each limit violation found in the chunks computed since the last call (for
    /// the service's count of violations by kind).
    pub fn take_violation_kinds(&mut self) -> Vec<String> {
        std::mem::take(&mut self.kinds)
    }
}

/// [`encode_evaluate`]'s pieces, each in its own buffer (a long answer sent as they are, not
/// copied into one).
pub fn evaluate_json_pieces(
    resp: &EvaluateResponse,
    threads: usize,
) -> Result<Vec<Vec<u8>>, serde_json::Error> {
    let mut pieces = Vec::new();
    encode_evaluate_pieces(resp, threads, |piece| {
        pieces.push(piece);
        Ok::<_, serde_json::Error>(Vec::new())
    })?;
    Ok(pieces)
}

/// Appends `sample`'s compact JSON to `buf`: exactly `serde_json::to_writer`'s bytes (the same
/// fields in the same order, numbers by the same shortest round-trip formatter, `null` for a
/// number that is not finite), the five always-present groups written here directly and the
/// optional groups by serde_json (a long answer's encoding is mostly these 25 numbers a sample).
pub fn encode_sample(buf: &mut Vec<u8>, sample: &SampleOut) -> Result<(), serde_json::Error> {
    // Every field named: a field added to SampleOut fails to compile here until it is written.
    let SampleOut {
        t,
        slider_position,
        slider_velocity,
        slider_acceleration,
        force,
        reactions,
        friction,
        contributions,
        links,
        u_angle,
        s_angle,
        stroke_margin,
        singularity,
        violations,
        motor_torque,
        motor_speed,
        motor_position,
    } = sample;
    let numbers = &mut zmij::Buffer::new();
    buf.reserve(5 + 25 * 24 + 80);
    buf.extend_from_slice(b"{\"t\":");
    number(buf, numbers, *t);
    six(buf, numbers, b",\"slider_position\":", slider_position);
    six(buf, numbers, b",\"slider_velocity\":", slider_velocity);
    six(buf, numbers, b",\"slider_acceleration\":", slider_acceleration);
    six(buf, numbers, b",\"force\":", force);
    optional(buf, b",\"reactions\":", reactions)?;
    optional(buf, b",\"friction\":", friction)?;
    optional(buf, b",\"contributions\":", contributions)?;
    optional(buf, b",\"links\":", links)?;
    optional(buf, b",\"u_angle\":", u_angle)?;
    optional(buf, b",\"s_angle\":", s_angle)?;
    optional(buf, b",\"stroke_margin\":", stroke_margin)?;
    optional(buf, b",\"singularity\":", singularity)?;
    optional(buf, b",\"violations\":", violations)?;
    for (key, v) in [
        (&b",\"motor_torque\":"[..], motor_torque),
        (b",\"motor_speed\":", motor_speed),
        (b",\"motor_position\":", motor_position),
    ] {
        if let Some(v) = v {
            six(buf, numbers, key, v);
        }
    }
    buf.push(b'}');
    Ok(())
}

/// A number as serde_json writes an `f64`.
#[inline]
fn number(buf: &mut Vec<u8>, numbers: &mut zmij::Buffer, v: f64) {
    if v.is_finite() {
        buf.extend_from_slice(numbers.format_finite(v).as_bytes());
    } else {
        buf.extend_from_slice(b"null");
    }
}

/// `key` and an array of six numbers.
#[inline]
fn six(buf: &mut Vec<u8>, numbers: &mut zmij::Buffer, key: &[u8], values: &[f64; 6]) {
    buf.extend_from_slice(key);
    buf.push(b'[');
    for (i, &v) in values.iter().enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        number(buf, numbers, v);
    }
    buf.push(b']');
}

/// `key` and the value, when there is one (`skip_serializing_if = "Option::is_none"`).
fn optional<T: serde::Serialize>(
    buf: &mut Vec<u8>,
    key: &[u8],
    value: &Option<T>,
) -> Result<(), serde_json::Error> {
    if let Some(v) = value {
        buf.extend_from_slice(key);
        serde_json::to_writer(&mut *buf, v)?;
    }
    Ok(())
}
