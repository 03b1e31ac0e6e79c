//! The counter sees what it must: a heap allocation and a reallocation count, a stack value
//! does not, another thread's allocations do not.

#[global_allocator]
static GLOBAL: padnav_testkit::CountingAlloc = padnav_testkit::CountingAlloc;

#[test]
fn it_counts_this_threads_allocations_only() {
    let before = padnav_testkit::allocs();
    let x = [0u64; 16];
    std::hint::black_box(&x);
    assert_eq!(
        padnav_testkit::allocs(),
        before,
        "a stack array allocates nothing"
    );
    let mut v: Vec<u64> = Vec::with_capacity(4);
    assert_eq!(padnav_testkit::allocs(), before + 1);
    v.extend(0..64);
    assert!(
        padnav_testkit::allocs() >= before + 2,
        "the growth reallocates"
    );
    let here = padnav_testkit::allocs();
    std::thread::scope(|s| {
        s.spawn(|| {
            for i in 0..1000 {
                std::hint::black_box(vec![1u8; 100 + i]);
            }
        });
    });
    std::hint::black_box(v);
    // spawning allocates on this thread (the handle, a few); the child's 1000 are its own
    let spawned = padnav_testkit::allocs() - here;
    assert!(
        spawned < 100,
        "{spawned} allocations counted here for one spawn"
    );
}
