//! The allocator of the `hexaslide` binary and of the bulk benchmark: `jemalloc!` makes
//! jemalloc, with [`MALLOC_CONF`], the global allocator of the program it is written in. The
//! library itself leaves its user's allocator alone.

#[doc(hidden)]
pub use tikv_jemallocator::Jemalloc;

/// jemalloc's options (README "Speed", bulk answers):
/// - `thp:always`: its memory on transparent huge pages. A long command's request, samples
///   and answers are hundreds of megabytes of fresh memory; with 4 KiB pages their page faults
///   cost more than the arithmetic.
/// - `narenas:1`: one arena for every thread. A long request runs on threads started for it;
///   each new thread took one of eight arenas, the memory another thread's request had freed
///   sat in the others, and every request faulted its buffers in anew (about a thousand page
///   faults for a 10,000-sample evaluate, none with one arena). Small allocations still come
///   from each thread's own cache.
pub const MALLOC_CONF: &std::ffi::CStr = c"thp:always,narenas:1";

/// jemalloc's options as its `malloc_conf` symbol (prefixed by tikv-jemalloc-sys), read
/// before `main`.
#[doc(hidden)]
#[repr(transparent)]
pub struct MallocConf(pub *const std::ffi::c_char);
// SAFETY: a pointer to a static string, never written.
unsafe impl Sync for MallocConf {}

/// Makes jemalloc with [`MALLOC_CONF`] the global allocator (write it once, at the top level
/// of a binary).
#[macro_export]
macro_rules! jemalloc {
    () => {
        #[global_allocator]
        static ALLOCATOR: $crate::allocator::Jemalloc = $crate::allocator::Jemalloc;
        #[unsafe(export_name = "_rjem_malloc_conf")]
        static MALLOC_CONF: $crate::allocator::MallocConf =
            $crate::allocator::MallocConf($crate::allocator::MALLOC_CONF.as_ptr());
    };
}
