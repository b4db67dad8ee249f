"""granwall.deck"""
