"""Built-in scenarios, shipped as package data (`wavewarp list`)."""
