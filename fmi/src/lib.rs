//! FMI 2.0 co-simulation boundary (filled by the FMU issue).
