//! Criterion benchmark of raw Tritech decoding (framing, mtHeadData, conversion to pings).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sonarwall::perf::{decode_tritech, tritech_capture};

fn decode(c: &mut Criterion) {
    let bytes = tritech_capture(16 << 20);
    let mut g = c.benchmark_group("decode");
    g.throughput(Throughput::Bytes(bytes.len() as u64))
        .sample_size(20);
    g.bench_function("tritech_16MB", |b| b.iter(|| decode_tritech(&bytes)));
    g.finish();
}

criterion_group!(benches, decode);
criterion_main!(benches);
