//! Relief → mesh, exports and preview (thesis ch. 6.2).
