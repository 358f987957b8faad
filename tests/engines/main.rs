mod contact_registry;
mod cross_engine;
mod rheology_registry;
