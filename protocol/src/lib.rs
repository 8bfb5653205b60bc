//! Wire types between the smallgain coordinator and its workers (the worker runtime is not built yet).
