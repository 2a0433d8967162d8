//! The Lyapunov-Krasovskii condition of Tao et al. (2025), eq. 66, as an SDP over Clarabel.
