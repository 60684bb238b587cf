"""mmsgen: symbolic dynamics of mobile multibody systems with persistent contacts, emitted as C.

The method is Mauny, Porez & Boyer, "Symbolic Dynamic Modelling of Locomotion Systems with
Persistent Contacts - Application to the 3D Bicycle", IFAC 2017.
"""
__version__ = "0.1.0"
