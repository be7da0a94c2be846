//! Relative positional features of Wakabayashi et al. (2025), Table 1 (in progress).
