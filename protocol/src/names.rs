//! The iceoryx2 service names of one eASD service instance.

/// The three iceoryx2 services behind one eASD service name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// Request-response service carrying the requests.
    pub rpc: String,
    /// Event the host notifies after sending a request.
    pub wake: String,
    /// Event the service notifies after sending a response.
    pub answered: String,
}

impl ServiceNames {
    /// The names for the eASD service `name` (`easd/NAME/rpc`, `/wake`, `/answered`).
    pub fn new(name: &str) -> Self {
        Self {
            rpc: format!("easd/{name}/rpc"),
            wake: format!("easd/{name}/wake"),
            answered: format!("easd/{name}/answered"),
        }
    }
}
