"""A thin service layer between the REST routes and the store (and, later, the runtime).

Each function opens its own transaction on the store, calls the store's services and
returns API schemas, so a route is: validate, call one function here, return.
"""
